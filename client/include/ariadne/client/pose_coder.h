#pragma once
// Perceptual deadband coding of the poses the client sends (Hinterseer, Steinbach et al.): a
// pose goes out only when it tells the server something it could not have guessed from the last
// one sent: the velocity left a Weber-fraction deadband around the last sent velocity, the
// position drifted from the last sent pose extrapolated at its velocity, the cell changed to one
// other than the last two sent (a hand trembling on a cell boundary is no news), or the
// keep-alive is due (the server answers every pose, and its answers are what keeps the client's
// watchdog from fading). docs/protocol.md, "Pose coding".
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

namespace ariadne::client {

enum class PoseCoding : std::uint8_t { Every, Deadband };
// Setup: "every" or "deadband"; throws std::invalid_argument naming --pose-coding otherwise.
PoseCoding poseCodingOf(const std::string& name);
const char* toString(PoseCoding c) noexcept;

struct PoseCodingConfig {
  // Every pose by default while the watchdog still fades on silence alone: the coding lengthens
  // every silence by up to a keep-alive (docs/protocol.md, Pose coding).
  PoseCoding coding = PoseCoding::Every;
  double weber = 0.1;            // k: the velocity deadband as a share of the last sent speed (Hinterseer's 10 %)
  double velocity_floor = 0.15;  // m/s (scene): the deadband's least width, above the operator's tremor
  double drift = 0.003;          // m (scene): how far the hand may stray from the extrapolated pose
  double keepalive_s = 0.04;     // the longest gap between poses: well below the watchdog's 0.1 s
  // Throws std::invalid_argument naming the flag of a value out of range.
  void check() const;
};

class PoseCoder {
 public:
  // Why a pose was sent, or Held when it was not; counted by reason.
  enum class Why : std::uint8_t { Held, Every, Forced, Cell, Velocity, Drift, KeepAlive };
  static constexpr std::size_t kWhys = 7;
  static const char* toString(Why w) noexcept;

  explicit PoseCoder(const PoseCodingConfig& c = {}) noexcept;
  // The pose the loop sampled at t_ns, offered at now_ns (both CLOCK_MONOTONIC): whether to send
  // it; when sent, it is the new reference. `force` sends it whatever the rule (no window held
  // yet, an answer overdue). No allocation, no throw.
  Why offer(std::int64_t now_ns, std::int64_t t_ns, const Eigen::Vector3d& q, const Eigen::Vector3d& v,
            std::int32_t cell, bool force) noexcept;
  // The sent pose extrapolated to t_ns: what the server can know of the hand without a new pose.
  Eigen::Vector3d predicted(std::int64_t t_ns) const noexcept;
  std::uint64_t count(Why w) const noexcept { return counts_[std::size_t(w)]; }
  std::uint64_t sent() const noexcept;
  const PoseCodingConfig& config() const noexcept { return c_; }

 private:
  Why decide(std::int64_t now_ns, std::int64_t t_ns, const Eigen::Vector3d& q, const Eigen::Vector3d& v,
             std::int32_t cell, bool force) const noexcept;
  PoseCodingConfig c_;
  std::int64_t keepalive_ns_;  // on the integer clock: a 40 ms keep-alive is every tenth 4 ms offer, exactly
  bool have_sent_ = false;
  std::int64_t sent_at_ = 0, sent_t_ = 0;  // when it went out; when the loop sampled it
  Eigen::Vector3d sent_q_ = Eigen::Vector3d::Zero(), sent_v_ = Eigen::Vector3d::Zero();
  std::int32_t sent_cell_ = -1, before_cell_ = -1;  // the cell of the last pose sent, and the one before it
  std::array<std::uint64_t, kWhys> counts_{};
};

}  // namespace ariadne::client
