#pragma once
// What the loop does when the link goes quiet: after `timeout_s` without a valid datagram the
// guidance fades to zero over `fade_s` while damping rises to `damping` (device N·s/m), and when
// datagrams come back it returns over `return_s`. Real-time safe: reads one atomic, no lock, no
// allocation, no throw.
#include <atomic>
#include <cstdint>

namespace ariadne::client {

struct WatchdogConfig {
  double timeout_s = 0.1;
  double fade_s = 0.5;
  double return_s = 0.5;
  double damping = 3.0;
};

class LinkWatchdog {
 public:
  void configure(const WatchdogConfig& c) noexcept { c_ = c; }
  // Network thread: a valid datagram arrived at `now_ns` (CLOCK_MONOTONIC).
  void heard(std::int64_t now_ns) noexcept { last_ns_.store(now_ns, std::memory_order_release); }
  // Loop: advances (the fade by the time since the last update, at least dt; the return by dt)
  // and returns the guidance gain in [0, 1].
  double update(std::int64_t now_ns, double dt) noexcept;
  double gain() const noexcept { return gain_; }
  // Extra damping to add now (device N·s/m): full when the guidance is gone.
  double damping() const noexcept { return (1.0 - gain_) * c_.damping; }
  bool linkUp() const noexcept { return up_; }
  std::uint64_t fades() const noexcept { return fades_; }
  // Longest time from the start of a fade to gain 0, in seconds (0 when no fade finished).
  double longestFade() const noexcept { return longest_fade_; }
  // Longest time from the last valid datagram to gain 0, in seconds: timeout plus fade, at most
  // one tick late (0 when no fade finished).
  double longestSilenceToZero() const noexcept { return longest_silence_; }

 private:
  WatchdogConfig c_;
  std::atomic<std::int64_t> last_ns_{0};
  double gain_ = 1.0, fading_for_ = 0, longest_fade_ = 0, longest_silence_ = 0;
  std::int64_t prev_ns_ = 0;  // the previous update
  bool up_ = true, counted_ = false;
  std::uint64_t fades_ = 0;
};

}  // namespace ariadne::client
