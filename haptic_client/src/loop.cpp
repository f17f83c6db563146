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

void LatenessHistogram::clear() noexcept { *this = LatenessHistogram{}; }

void LatenessHistogram::record(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  int bin;
  if (ns < std::int64_t(kLinearBins) * 1000) {
    bin = int(ns / 1000);
  } else {
    std::int64_t lo = std::int64_t(kLinearBins) * 1000;  // lower edge of the octave
    int k = 0;
    while (ns >= 2 * lo && k < kOctaves - 1) {
      lo *= 2;
      ++k;
    }
    const int sub = int(std::min<std::int64_t>(kPerOctave - 1, (ns - lo) * kPerOctave / lo));
    bin = kLinearBins + k * kPerOctave + sub;
  }
  ++bins_[std::size_t(bin)];
  ++count_;
  sum_ns_ += double(ns);
  max_ns_ = std::max(max_ns_, ns);
}

void LatenessHistogram::merge(const LatenessHistogram& o) noexcept {
  for (std::size_t b = 0; b < bins_.size(); ++b) bins_[b] += o.bins_[b];
  count_ += o.count_;
  sum_ns_ += o.sum_ns_;
  max_ns_ = std::max(max_ns_, o.max_ns_);
}

double LatenessHistogram::percentileUs(double p) const noexcept {
  if (count_ == 0 || !(p > 0)) return 0;
  const auto need = static_cast<std::uint64_t>(std::ceil(std::min(p, 1.0) * double(count_)));
  std::uint64_t seen = 0;
  for (int b = 0; b < kLinearBins + kLogBins; ++b) {
    seen += bins_[b];
    if (seen >= need) {
      double edge = double(b + 1);
      if (b >= kLinearBins) {  // upper edge of sub-bin `sub` of octave k, in µs
        const int k = (b - kLinearBins) / kPerOctave, sub = (b - kLinearBins) % kPerOctave;
        edge = double(kLinearBins) * std::ldexp(1.0, k) * (1.0 + double(sub + 1) / kPerOctave);
      }
      return std::min(edge, maxUs());
    }
  }
  return maxUs();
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
