#include "ariadne/client/watchdog.h"

#include <algorithm>

namespace ariadne::client {

const char* toString(FadeReason r) noexcept {
  switch (r) {
    case FadeReason::None: return "none";
    case FadeReason::StaleModel: return "stale-model";
    case FadeReason::OutOfCache: return "out-of-cache";
  }
  return "?";
}

// Real-time safe: atomics read, nothing allocated, nothing thrown.
double LinkWatchdog::update(std::int64_t now_ns, double dt, bool in_cache) noexcept {
  const std::int64_t last = last_ns_.load(std::memory_order_acquire);
  const double silent = last > 0 ? double(now_ns - last) * 1e-9 : 1e9;
  const double age = silent + 0.5e-9 * double(std::max<std::int64_t>(0, rtt_ns_.load(std::memory_order_acquire)));
  const bool still = static_.load(std::memory_order_acquire);
  // The fade runs on the clock, not on ticks: a loop that missed deadlines (ticks skipped after an
  // overrun) still has no guidance by timeout + fade. The return runs on ticks, one dt at a time,
  // so that it stays smooth whatever the loop's lateness.
  const double elapsed = prev_ns_ > 0 ? double(now_ns - prev_ns_) * 1e-9 : dt;
  const double fadeStep = std::max(dt, elapsed);
  prev_ns_ = now_ns;
  up_ = silent <= c_.timeout_s;
  const bool stale = still ? !up_ && !in_cache : age > c_.timeout_s;
  if (!stale) {
    gain_ = c_.return_s > 0 ? std::min(1.0, gain_ + dt / c_.return_s) : 1.0;
    fading_for_ = 0;
    counted_ = false;
    reason_ = FadeReason::None;
    return gain_;
  }
  reason_ = still ? FadeReason::OutOfCache : FadeReason::StaleModel;
  if (!counted_ && gain_ > 0) {
    ++fades_;
    ++by_reason_[std::size_t(reason_)];
    counted_ = true;
  }
  if (gain_ > 0) {
    // A model that went stale fades only for the time past its bound; leaving the cache, at once.
    const double step = still ? fadeStep : std::min(fadeStep, age - c_.timeout_s);
    fading_for_ += step;
    gain_ = c_.fade_s > 0 ? std::max(0.0, gain_ - step / c_.fade_s) : 0.0;
    if (gain_ == 0) {
      longest_fade_ = std::max(longest_fade_, fading_for_);
      longest_silence_ = std::max(longest_silence_, silent);
    }
  }
  return gain_;
}

}  // namespace ariadne::client
