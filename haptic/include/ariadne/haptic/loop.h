#pragma once
// The 1 kHz loop: absolute deadlines (no drift), overrun counting and a lateness histogram, as a
// free function over a clock so that tests and experiments can run it in simulated time
// (SimClock, as fast as the CPU allows) and the device computer in real time (MonotonicClock).
#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "ariadne/common/histogram.h"

namespace ariadne::haptic {

using ariadne::LatenessHistogram;

// What one wake-up did to the schedule. Pure arithmetic, tested on its own.
struct DeadlineStep {
  std::int64_t next_ns = 0;  // the next deadline to sleep until
  std::uint32_t missed = 0;  // deadlines that passed while the body ran (overruns); they are skipped
};
// After a tick whose deadline was `deadline_ns` finished at `end_ns`: the next deadline is one
// period on, unless the body ran past it; then every passed deadline counts as missed and the loop
// keeps its phase (next = deadline + (missed + 1)·period). Real-time safe.
DeadlineStep advanceDeadline(std::int64_t deadline_ns, std::int64_t end_ns, std::int64_t period_ns) noexcept;

struct LoopStats {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;  // deadlines missed because a tick ran past the next one
  LatenessHistogram lateness;
};

// What the body tells the loop after each tick.
enum class TickResult : std::uint8_t { Continue, Stop };
// Why the loop returned.
enum class LoopResult : std::uint8_t { TickLimit, BodyStopped, StopRequested };
const char* toString(LoopResult r) noexcept;

// CLOCK_MONOTONIC and clock_nanosleep(TIMER_ABSTIME): the real-time clock of the device computer.
struct MonotonicClock {
  std::int64_t now() noexcept;
  void sleepUntil(std::int64_t t_ns) noexcept;  // returns at once when t_ns has passed
};

// Simulated time: sleeping jumps to the deadline, so a loop runs as fast as its body.
struct SimClock {
  std::int64_t t_ns = 0;
  std::int64_t now() noexcept { return t_ns; }
  void sleepUntil(std::int64_t t) noexcept {
    if (t > t_ns) t_ns = t;
  }
};

// Runs body(tick, t_s, dt_s) at absolute deadlines start + k·period until the body returns Stop,
// max_ticks have run (0 = no limit) or *stop becomes true. dt_s is the nominal period; t_s is the
// deadline's time since the start. Real-time safe when the body is: the loop itself allocates
// nothing, takes no lock and does not throw.
template <class Clock, class Body>
LoopResult runDeadlineLoop(Clock& clock, std::int64_t period_ns, std::uint64_t max_ticks, Body&& body, LoopStats& stats,
                           const std::atomic<bool>* stop = nullptr) noexcept {
  const double dt = double(period_ns) * 1e-9;
  const std::int64_t start = clock.now();
  std::int64_t deadline = start + period_ns;
  for (std::uint64_t k = 0; max_ticks == 0 || k < max_ticks; ++k) {
    if (stop && stop->load(std::memory_order_relaxed)) return LoopResult::StopRequested;
    clock.sleepUntil(deadline);
    stats.lateness.record(clock.now() - deadline);
    ++stats.ticks;
    if (body(k, double(deadline - start) * 1e-9, dt) == TickResult::Stop) return LoopResult::BodyStopped;
    const DeadlineStep s = advanceDeadline(deadline, clock.now(), period_ns);
    stats.overruns += s.missed;
    deadline = s.next_ns;
  }
  return LoopResult::TickLimit;
}

// Asks for SCHED_FIFO at `priority` and locks memory (mlockall). Setup only. Each part that is
// not permitted is reported, never fatal; `line` is the one log line to print.
struct RealtimeSetup {
  bool fifo = false;
  bool memory_locked = false;
  std::string line;
};
RealtimeSetup tryRealtime(int priority = 80);

}  // namespace ariadne::haptic
