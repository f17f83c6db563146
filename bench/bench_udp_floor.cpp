// bench_udp_floor [--datagrams N] [--size B]
// What this machine's kernel charges for one UDP datagram on loopback, sent one system call each
// (as a device client does) and in batches of 64 (sendmmsg/recvmmsg, as the server does): CPU
// seconds of the sending and the receiving thread per datagram. A pose costs two datagrams, so
// this bounds how many 1 kHz sessions the machine can carry at all, whatever runs above it.
// Prints one JSON line. Loopback only, bounded in count.
#include <arpa/inet.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <thread>
#include <vector>

#include "loopback_socket.h"

namespace {

double threadCpu() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Cost {
  double send_us = 0, recv_us = 0;
  long delivered = 0;
};

// Sends `n` datagrams of `size` bytes from one thread to another, `batch` per call (1: send/recv).
Cost measure(long n, std::size_t size, unsigned batch) {
  sockaddr_in a{};
  const int rx = ariadne::bench::loopbackUdpSocket(&a);
  int big = 16 << 20;
  setsockopt(rx, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  // What the kernel granted (rmem_max caps the request): the sender keeps no more in flight than
  // that holds, at a generous 2 kB of accounting a datagram, so a busy machine drops none.
  int granted = 0;
  socklen_t len = sizeof granted;
  getsockopt(rx, SOL_SOCKET, SO_RCVBUF, &granted, &len);
  const long window = std::clamp<long>(granted / 2048, 64, 20000);
  timeval tv{1, 0};  // the receiver gives up after 1 s of silence (a datagram the kernel dropped)
  setsockopt(rx, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::atomic<long> got{0};
  Cost c;
  std::thread receiver([&] {
    const double c0 = threadCpu();
    std::vector<std::array<char, 2048>> buf(64);
    std::vector<iovec> io(64);
    std::vector<mmsghdr> m(64);
    for (std::size_t k = 0; k < 64; ++k) {
      io[k] = {buf[k].data(), buf[k].size()};
      m[k].msg_hdr.msg_iov = &io[k];
      m[k].msg_hdr.msg_iovlen = 1;
    }
    while (got.load() < n) {
      const int k = batch > 1 ? recvmmsg(rx, m.data(), 64, MSG_WAITFORONE, nullptr)
                              : (recv(rx, buf[0].data(), buf[0].size(), 0) >= 0 ? 1 : -1);
      if (k <= 0) break;
      got += k;
    }
    c.recv_us = 1e6 * (threadCpu() - c0) / double(n);
  });
  const int tx = socket(AF_INET, SOCK_DGRAM, 0);
  connect(tx, reinterpret_cast<sockaddr*>(&a), sizeof a);
  std::vector<char> payload(size, 'a');
  std::vector<iovec> io(batch);
  std::vector<mmsghdr> m(batch);
  for (unsigned k = 0; k < batch; ++k) {
    io[k] = {payload.data(), payload.size()};
    m[k].msg_hdr.msg_iov = &io[k];
    m[k].msg_hdr.msg_iovlen = 1;
  }
  const double c0 = threadCpu();
  for (long sent = 0; sent < n;) {
    const long k = batch > 1 ? sendmmsg(tx, m.data(), unsigned(std::min<long>(batch, n - sent)), 0)
                             : (send(tx, payload.data(), payload.size(), 0) >= 0 ? 1 : 0);
    sent += std::max(0L, k);
    while (sent - got.load() > window) std::this_thread::yield();  // never overrun the receive buffer
  }
  c.send_us = 1e6 * (threadCpu() - c0) / double(n);
  receiver.join();
  c.delivered = got.load();
  close(tx);
  close(rx);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"CPU per UDP datagram on loopback, one by one and batched."};
  long n = 200000;
  std::size_t size = 100;
  app.add_option("--datagrams", n, "datagrams per measurement")->check(CLI::Range(1000L, 100000000L));
  app.add_option("--size", size, "bytes per datagram (a pose with its tag is about 100)")->check(CLI::Range(1, 1400));
  CLI11_PARSE(app, argc, argv);
  const Cost single = measure(n, size, 1), batched = measure(n, size, 64);
  // Two datagrams per pose. All batched: the bound for any design; the server batched and each
  // device client one call per datagram: the bound for this system's shape.
  const double cores = double(std::max(1u, std::thread::hardware_concurrency()));
  const double allBatched = 2 * (batched.send_us + batched.recv_us);
  const double serverBatched = batched.send_us + batched.recv_us + single.send_us + single.recv_us;
  std::printf(
      "{\"datagrams\": %ld, \"size\": %zu, \"cores\": %.0f, \"single\": {\"send_us\": %.3f, \"recv_us\": %.3f}, "
      "\"batched64\": {\"send_us\": %.3f, \"recv_us\": %.3f}, \"kernel_us_per_pose\": {\"all_batched\": %.3f, "
      "\"server_batched\": %.3f}, \"ceiling_sessions_1khz\": {\"all_batched\": %.0f, \"server_batched\": %.0f}}\n",
      n, size, cores, single.send_us, single.recv_us, batched.send_us, batched.recv_us, allBatched, serverBatched,
      cores * 1e3 / allBatched, cores * 1e3 / serverBatched);
  return single.delivered == n && batched.delivered == n ? 0 : 1;
}
