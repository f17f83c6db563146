#pragma once
// One sender thread of the link test: its share of the sessions, each with its own handshake,
// session key and pose stream, and what it measured. Each Sender is driven by one thread; only
// ThreadResult's live counters are read by another (the progress line), under its mutex.
#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ariadne/common/histogram.h"
#include "ariadne/linktest/linktest.h"
#include "ariadne/wire/channel_codec.h"
#include "ariadne/wire/handshake.h"
#include "ariadne/wire/link.h"
#include "ariadne/wire/transport.h"

namespace ariadne::linktest {

inline std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// One second of the test, by the send time of the poses.
struct Second {
  std::uint64_t sent = 0, answered = 0;
  LatenessHistogram rtt;
};

// What one sender thread measured.
struct ThreadResult {
  std::mutex m;  // guards `live` for the progress line
  std::uint64_t live_sent = 0, live_answered = 0;
  LatenessHistogram live_rtt;  // answers that arrived since the last progress line
  std::vector<Second> seconds;
  std::uint64_t reordered = 0, duplicates = 0, late = 0, generator_late = 0, windows = 0;
  std::uint64_t dropped_forged = 0, dropped_replayed = 0, dropped_malformed = 0;
  std::uint64_t server_received = 0, stats_answers = 0;
  std::map<std::string, std::uint64_t> refused;
  std::size_t opened = 0, failed = 0;
  std::string error;
  wire::ImpairCounters impairment;
};

class Sender {
 public:
  // Sessions first .. first+count-1 of the load; `index` (the thread's) gives the impairment
  // its own stream. Throws as netsim::makeClientGroup does.
  Sender(const LinkTestConfig& cfg, std::size_t first, std::size_t count, int index, ThreadResult& out);

  // Opens every session; returns when each is open or has failed.
  void open();
  // The pose streams, from t0 for the configured duration, then a drain for late answers.
  void stream(std::int64_t t0, std::int64_t drain_ns, const std::atomic<bool>& stop);
  // Asks each session for the server's counts, then says Bye.
  void finish(std::int64_t wait_ns);

 private:
  // One session of the load.
  struct Member {
    enum class State : std::uint8_t { Waiting, Hello, Open, Failed } state = State::Waiting;
    wire::SecureLink link;
    std::optional<wire::HelloAttempt> attempt;  // one per session, its Hello resent with backoff
    std::int64_t retry_at = 0;
    std::uint64_t session = 0;
    std::string refused;
    std::int64_t next_pose = 0;
    // Send times of the last ring.size() poses, by sequence; a pose's answer echoes its send time.
    std::vector<std::int64_t> ring;
    std::vector<char> acked;
    std::uint64_t seq = 0, highest_answered = 0;
    std::optional<wire::WindowAssembler> assembler;
    bool has_window = false;
    std::uint64_t epoch = 0, window = 0;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    bool stats_answered = false;
    std::uint64_t server_received = 0;
  };

  void sendEnvelope(std::size_t i, wire::SecureLink& l, wire::Envelope& e, wire::Stream s);
  void sendHello(std::size_t i, std::int64_t now);
  void sendPose(std::size_t i, std::int64_t now);
  std::size_t secondOf(std::int64_t t) const;
  void onAnswer(Member& m, std::int64_t echo, std::int64_t now);
  void onHandshake(Member& m, std::span<const std::uint8_t> d, std::int64_t now);
  void onDatagram(std::size_t i, std::span<const std::uint8_t> d);

  const LinkTestConfig& cfg_;
  std::size_t first_;
  ThreadResult& out_;
  std::vector<Member> members_;
  std::unique_ptr<wire::ClientGroup> group_;
  std::int64_t period_ns_ = 1'000'000, t0_ = 0;
};

}  // namespace ariadne::linktest
