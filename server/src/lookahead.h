#pragma once
// How far ahead of the user a session's window must reach (docs/protocol.md, "A window sized by
// the link"). A window decided on a pose lands one round trip after the pose left the client;
// until then the user goes on in the window it has. So the window must reach the distance the
// user covers in that time, `need` = speed × (round trip + 4 × jitter + the re-sends a lost
// chunk costs + the gap between poses), and a new one is sent while the old still reaches
// (1 + margin) / 2 × need: with margin 2 the new window lands with half a `need` to spare.
// Network thread only.
#include <chrono>
#include <cstdint>
#include <optional>

namespace ariadne::server {

class Lookahead {
 public:
  using Clock = std::chrono::steady_clock;
  // `resend_s`: the server's floor between copies of a window the client has not reported;
  // `prior_speed`: the user's expected top speed (scene m/s) until poses show how fast it goes.
  explicit Lookahead(double resend_s = 0.06, double prior_speed = 0) : resend_floor_s_(resend_s), speed_(prior_speed) {}

  // A pose: the user's speed (scene m/s), the round trip and link quality the client reports (if
  // any), the client's send time and the arrival here. Bad figures (non-finite, out of range)
  // are ignored.
  void onPose(double speed, std::optional<double> rtt_ms, std::optional<double> quality, std::int64_t device_time_ns,
              Clock::time_point arrival);

  // Seconds between copies of a window the client has not reported complete: an eighth of the
  // round trip, at least the server's floor and at most 0.25 s (a lost chunk then costs little
  // more than its copy, and a 1 s round trip sends each window 8 times before it can hear back).
  double resendS() const noexcept;
  // Scene metres the user may cover before a window decided now is in use.
  double need() const noexcept;
  double rttS() const noexcept { return srtt_s_; }

 private:
  double resend_floor_s_;
  double speed_, srtt_s_ = 0, jitter_s_ = 0, gap_s_ = 0;
  bool have_rtt_ = false, have_pose_ = false;
  bool lossless_ = false;  // the client reports every recent pose answered: no re-sends to wait for
  std::int64_t last_sent_ns_ = 0;
  Clock::time_point last_arrival_{};
};

}  // namespace ariadne::server
