#pragma once
// What the loop does when what it renders goes stale (docs/protocol.md, "Why silence alone does
// not fade"): the guidance fades to zero over `fade_s` while damping rises to `damping` (device
// N·s/m), and returns over `return_s` once it is valid again. Stale means:
//  - in a world whose obstacles may move: the model is older than `timeout_s` (the silence since
//    the newest valid datagram plus half the link's round trip, the age it had when it arrived);
//  - in a static world (the server says so at the handshake): the link has been silent longer
//    than `timeout_s` and the user is outside the cached window, or at its last cell. Inside it
//    the cached channel stays true: the world it was planned in cannot have changed.
// Real-time safe: reads atomics, no lock, no allocation, no throw.
#include <array>
#include <atomic>
#include <cstdint>

namespace ariadne::client {

struct WatchdogConfig {
  double timeout_s = 0.1;  // the model-age bound (a world that may move), the silence bound (a static one)
  double fade_s = 0.5;
  double return_s = 0.5;
  double damping = 3.0;
};

// Why the guidance faded, in the report and the live view.
enum class FadeReason : std::uint8_t {
  None,        // not fading
  StaleModel,  // the obstacles may move and the model is older than its bound
  OutOfCache,  // a static world, a silent link, and the user outside the cached window (or at its end)
};
const char* toString(FadeReason r) noexcept;

class LinkWatchdog {
 public:
  void configure(const WatchdogConfig& c) noexcept { c_ = c; }
  // Network thread: a valid datagram arrived at `now_ns` (CLOCK_MONOTONIC).
  void heard(std::int64_t now_ns) noexcept { last_ns_.store(now_ns, std::memory_order_release); }
  // Network thread: what the server said of its world at the handshake (static: no obstacle moves).
  void setStaticWorld(bool s) noexcept { static_.store(s, std::memory_order_release); }
  // Network thread: the link's round trip without its queueing (the client gives the least of
  // the recent ones), for the model's age.
  void setRoundTrip(double rtt_s) noexcept { rtt_ns_.store(std::int64_t(rtt_s * 1e9), std::memory_order_release); }
  // Loop: advances (the fade by the time since the last update, at least dt; the return by dt)
  // and returns the guidance gain in [0, 1]. `in_cache`: the user is inside the cached window and
  // not at its last cell (the previous tick's guidance state).
  double update(std::int64_t now_ns, double dt, bool in_cache = true) noexcept;
  double gain() const noexcept { return gain_; }
  // Extra damping to add now (device N·s/m): full when the guidance is gone.
  double damping() const noexcept { return (1.0 - gain_) * c_.damping; }
  bool linkUp() const noexcept { return up_; }
  bool staticWorld() const noexcept { return static_.load(std::memory_order_acquire); }
  FadeReason reason() const noexcept { return reason_; }
  std::uint64_t fades() const noexcept { return fades_; }
  std::uint64_t fades(FadeReason r) const noexcept { return by_reason_[std::size_t(r)]; }
  // Longest time from the start of a fade to gain 0, in seconds (0 when no fade finished).
  double longestFade() const noexcept { return longest_fade_; }
  // Longest time from the last valid datagram to gain 0, in seconds: timeout plus fade, at most
  // one tick late (0 when no fade finished).
  double longestSilenceToZero() const noexcept { return longest_silence_; }

 private:
  WatchdogConfig c_;
  std::atomic<std::int64_t> last_ns_{0}, rtt_ns_{0};
  std::atomic<bool> static_{false};
  double gain_ = 1.0, fading_for_ = 0, longest_fade_ = 0, longest_silence_ = 0;
  std::int64_t prev_ns_ = 0;  // the previous update
  bool up_ = true, counted_ = false;
  FadeReason reason_ = FadeReason::None;
  std::uint64_t fades_ = 0;
  std::array<std::uint64_t, 3> by_reason_{};
};

}  // namespace ariadne::client
