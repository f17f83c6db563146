#pragma once
// Lock-free, wait-free hand-over of the newest value from one writer thread to one reader thread
// (the network thread to the 1 kHz loop, and back for poses). Three slots: the writer fills its
// back slot and publishes it; the reader takes the newest published slot. Neither ever waits for
// the other, and no slot is allocated or freed after construction.
#include <array>
#include <atomic>
#include <cstdint>

namespace ariadne::haptic {

template <class T>
class TripleBuffer {
 public:
  // Writer side.
  T& back() noexcept { return slots_[back_]; }
  void publish() noexcept {
    const std::uint8_t prev = middle_.exchange(std::uint8_t(back_ | kFresh), std::memory_order_acq_rel);
    back_ = prev & kIndex;
  }
  // Reader side. True when a newer value was taken; front() is then that value.
  bool update() noexcept {
    if (!(middle_.load(std::memory_order_relaxed) & kFresh)) return false;
    const std::uint8_t prev = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = prev & kIndex;
    return true;
  }
  T& front() noexcept { return slots_[front_]; }
  const T& front() const noexcept { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kFresh = 4, kIndex = 3;
  std::array<T, 3> slots_{};
  std::uint8_t back_ = 0, front_ = 1;
  std::atomic<std::uint8_t> middle_{2};
};

}  // namespace ariadne::haptic
