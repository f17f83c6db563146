#include "ariadne/haptic/loop.h"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace ariadne::haptic {

DeadlineStep advanceDeadline(std::int64_t deadline_ns, std::int64_t end_ns, std::int64_t period_ns) noexcept {
  DeadlineStep s;
  if (period_ns <= 0) period_ns = 1;
  s.next_ns = deadline_ns + period_ns;
  if (end_ns > s.next_ns) {
    // Deadlines deadline + k·period with k >= 1 that lie strictly before end_ns.
    const std::int64_t passed = (end_ns - deadline_ns - 1) / period_ns;
    s.missed = static_cast<std::uint32_t>(std::min<std::int64_t>(passed, UINT32_MAX));
    s.next_ns = deadline_ns + (passed + 1) * period_ns;
  }
  return s;
}

const char* toString(LoopResult r) noexcept {
  switch (r) {
    case LoopResult::TickLimit: return "tick limit";
    case LoopResult::BodyStopped: return "body stopped";
    case LoopResult::StopRequested: return "stop requested";
  }
  return "?";
}

std::int64_t MonotonicClock::now() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void MonotonicClock::sleepUntil(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = t_ns / 1000000000;
  ts.tv_nsec = t_ns % 1000000000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

RealtimeSetup tryRealtime(int priority) {
  RealtimeSetup r;
  sched_param sp{};
  sp.sched_priority = std::clamp(priority, sched_get_priority_min(SCHED_FIFO), sched_get_priority_max(SCHED_FIFO));
  std::string fifo, lock;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
    r.fifo = true;
    fifo = "SCHED_FIFO priority " + std::to_string(sp.sched_priority);
  } else {
    fifo = std::string("SCHED_FIFO refused (") + std::strerror(errno) + "), running SCHED_OTHER";
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.memory_locked = true;
    lock = "memory locked";
  } else {
    lock = std::string("mlockall refused (") + std::strerror(errno) + "), pages may fault";
  }
  r.line = "real-time: " + fifo + ", " + lock;
  return r;
}

}  // namespace ariadne::haptic
