#include "lookahead.h"

#include <algorithm>
#include <cmath>

namespace ariadne::server {

namespace {
// The peak speed decays with this time constant: a user who paused is still expected to go on
// at the speed of a moment ago.
constexpr double kSpeedMemoryS = 3.0;
}  // namespace

void Lookahead::onPose(double speed, std::optional<double> rtt_ms, std::optional<double> quality,
                       std::int64_t device_time_ns, Clock::time_point arrival) {
  if (quality && *quality >= 0 && *quality <= 1) lossless_ = *quality >= 0.99;
  if (have_pose_) {
    const double dt = std::chrono::duration<double>(arrival - last_arrival_).count();
    const double sent = double(device_time_ns - last_sent_ns_) * 1e-9;
    // Reordered or repeated poses say nothing of the gap or the jitter.
    if (dt >= 0 && sent > 0 && sent < 10) {
      speed_ *= std::exp(-dt / kSpeedMemoryS);
      // RFC 3550's interarrival jitter: the change in transit time, smoothed over 16 poses.
      jitter_s_ += (std::abs(dt - sent) - jitter_s_) / 16;
      gap_s_ += (sent - gap_s_) / 16;
    }
  }
  if (!have_pose_ || device_time_ns > last_sent_ns_) {
    last_sent_ns_ = device_time_ns;
    last_arrival_ = arrival;
    have_pose_ = true;
  }
  if (std::isfinite(speed) && speed >= 0) speed_ = std::max(speed_, speed);
  if (rtt_ms && std::isfinite(*rtt_ms) && *rtt_ms >= 0 && *rtt_ms < 60e3) {
    const double r = *rtt_ms * 1e-3;
    srtt_s_ = have_rtt_ ? srtt_s_ + (r - srtt_s_) / 8 : r;
    have_rtt_ = true;
  }
}

double Lookahead::resendS() const noexcept {
  return std::clamp(srtt_s_ / 8, resend_floor_s_, std::max(0.25, resend_floor_s_));
}

double Lookahead::need() const noexcept {
  // A lost chunk costs up to two more copies at 20–30 % loss before the window is whole; until
  // the client has said its link loses nothing, it may.
  return speed_ * (srtt_s_ + 4 * jitter_s_ + (lossless_ ? 0 : 2 * resendS()) + gap_s_);
}

}  // namespace ariadne::server
