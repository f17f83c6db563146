#include "ariadne/client/watchdog.h"

#include <algorithm>

namespace ariadne::client {

double LinkWatchdog::update(std::int64_t now_ns, double dt) noexcept {
  const std::int64_t last = last_ns_.load(std::memory_order_acquire);
  const double silent = last > 0 ? double(now_ns - last) * 1e-9 : 1e9;
  // The fade runs on the clock, not on ticks: a loop that missed deadlines (ticks skipped after an
  // overrun) still has no guidance by timeout + fade. The return runs on ticks, one dt at a time,
  // so that it stays smooth whatever the loop's lateness.
  const double elapsed = prev_ns_ > 0 ? double(now_ns - prev_ns_) * 1e-9 : dt;
  const double fadeStep = std::max(dt, elapsed);
  prev_ns_ = now_ns;
  up_ = silent <= c_.timeout_s;
  if (up_) {
    gain_ = c_.return_s > 0 ? std::min(1.0, gain_ + dt / c_.return_s) : 1.0;
    fading_for_ = 0;
    counted_ = false;
  } else {
    if (!counted_ && gain_ > 0) {
      ++fades_;
      counted_ = true;
    }
    if (gain_ > 0) {
      const double step = std::min(fadeStep, silent - c_.timeout_s);  // only the time past the timeout
      fading_for_ += step;
      gain_ = c_.fade_s > 0 ? std::max(0.0, gain_ - step / c_.fade_s) : 0.0;
      if (gain_ == 0) {
        longest_fade_ = std::max(longest_fade_, fading_for_);
        longest_silence_ = std::max(longest_silence_, silent);
      }
    }
  }
  return gain_;
}

}  // namespace ariadne::client
