#pragma once
// The link load test (ariadne-linktest): N real sessions against a running planning server, each
// with its own handshake, session key and pose stream at a fixed rate, for a bounded time. Every
// pose is answered by the server at once (docs/protocol.md), so each answer gives one round trip;
// the test counts what was sent, answered, lost, reordered and duplicated, per second and in
// total, and checks requirements like ddsperf's -Q. docs/operations.md.
#include <atomic>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/netsim/impair.h"
#include "ariadne/wire/frame.h"
#include "ariadne/wire/transport.h"

namespace ariadne::linktest {

struct LinkTestConfig {
  wire::TransportKind transport = wire::TransportKind::Udp;
  std::string host = "127.0.0.1";
  std::uint16_t port = 7700;
  std::string scene_name;  // dds: the scene whose server to load
  int dds_domain = 0;
  std::size_t clients = 1;
  double rate_hz = 1000;  // poses per second, each session
  double duration_s = 10;
  std::optional<wire::Key> key;  // nullopt: insecure
  wire::Method method = wire::METHOD_CHANNELS;
  netsim::Impairment impairment;  // applied on this side, both ways
  int threads = 1;                // sessions are split between this many sender threads
  int server_pid = 0;             // whose CPU to report; 0: find the UDP server's process
  double handshake_timeout_s = 20;
  int max_pending_hellos = 32;  // sessions opening at once
};

// One --require: KEY OP NUMBER, e.g. "loss<=0.001", "rtt_p99_us<2000".
struct Requirement {
  std::string text, key, op;
  double value = 0;
  // Throws std::invalid_argument naming the expression and what is wrong with it.
  static Requirement parse(const std::string& text);
  bool holds(double measured) const noexcept;
  static const std::vector<std::string>& keys();  // what KEY may be
};

// The exit codes of ariadne-linktest.
enum ExitCode : int {
  kPassed = 0,
  kCannotRun = 1,  // no server, no session opened, a setup error
  kBadInput = 2,   // the command line
  kRequirementFailed = 3,
  kSessionsFailed = 4,  // some sessions never opened (refused or unanswered)
};

// Runs the test; progress (if set) gets one line per second while it runs. Returns the report:
// {"clients", "transport", "rate_hz", "sent", "received", "loss", "rtt_us": {"p50", "p90",
// "p99", "max"}, ...} (docs/operations.md lists every key). Throws std::runtime_error when it
// cannot run at all (no session opened).
nlohmann::json runLinkTest(const LinkTestConfig& cfg, const std::function<void(const std::string&)>& progress,
                           const std::atomic<bool>& stop);

// The value of a requirement's key in a report (throws std::invalid_argument for an unknown key).
double reportValue(const nlohmann::json& report, const std::string& key);

}  // namespace ariadne::linktest
