#pragma once
// The 1 kHz loop clocked by the device: for a device that paces its own servo loop (OpenHaptics'
// scheduler, DHD's), each tick starts when the device's does, not on the client's timer.
#include <algorithm>
#include <atomic>
#include <cstdint>

#include "ariadne/haptic/device.h"
#include "ariadne/haptic/loop.h"

namespace ariadne::haptic {

// Runs body(tick, t_s, dt_s, ticked) after each device.waitTick(stall_ns): `ticked` is false when
// the device's clock stalled (no tick within stall_ns), and the body then treats the device as
// failing. t_s is the time since the start, dt_s the nominal period. Lateness records how far
// each interval between ticks exceeded the period, overruns the periods such an interval
// skipped. Stops as runDeadlineLoop does. Real-time safe when the body and the device are.
template <class Body>
LoopResult runDeviceClockedLoop(HapticDevice& device, std::int64_t period_ns, std::int64_t stall_ns,
                                std::uint64_t max_ticks, Body&& body, LoopStats& stats,
                                const std::atomic<bool>* stop = nullptr) noexcept {
  MonotonicClock clock;
  const double dt = double(period_ns) * 1e-9;
  const std::int64_t start = clock.now();
  std::int64_t prev = start;
  for (std::uint64_t k = 0; max_ticks == 0 || k < max_ticks; ++k) {
    if (stop && stop->load(std::memory_order_relaxed)) return LoopResult::StopRequested;
    const bool ticked = device.waitTick(stall_ns) == DeviceStatus::Ok;
    const std::int64_t now = clock.now(), late = now - prev - period_ns;
    prev = now;
    stats.lateness.record(std::max<std::int64_t>(0, late));
    if (late >= period_ns / 2) stats.overruns += std::uint64_t((late + period_ns / 2) / period_ns);
    ++stats.ticks;
    if (body(k, double(now - start) * 1e-9, dt, ticked) == TickResult::Stop) return LoopResult::BodyStopped;
  }
  return LoopResult::TickLimit;
}

}  // namespace ariadne::haptic
