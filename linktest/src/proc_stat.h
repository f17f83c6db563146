#pragma once
// What /proc shows about a process on this machine: which one owns a UDP port, and its CPU time.
// Linux only; every function answers "unknown" (0 or -1) rather than throwing.
#include <cstdint>

namespace ariadne::linktest {

// The pid of the process holding a UDP socket bound to `port` (IPv4 or IPv6), or 0.
int pidOfUdpPort(std::uint16_t port);
// User plus system CPU seconds `pid` has used, or -1 when it cannot be read.
double cpuSeconds(int pid);
// Resident memory of `pid` in KiB (VmRSS), or -1 when it cannot be read.
std::int64_t rssKb(int pid);
// This process's own user plus system CPU seconds.
double selfCpuSeconds();

}  // namespace ariadne::linktest
