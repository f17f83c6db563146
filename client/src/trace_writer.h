#pragma once
// --trace FILE: the run as CSV at a chosen rate, written on a thread of its own so that the
// 1 kHz loop only fills a triple-buffer slot (Handoff::trace) and never waits on the disk.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include "handoff.h"

namespace ariadne::client {

class TraceWriter {
 public:
  // Setup: opens (truncates) the file and writes the header. Throws std::invalid_argument naming
  // the file when it cannot be opened, or for a rate outside (0, 1000] Hz.
  TraceWriter(const std::string& path, double rate_hz, haptic::TripleBuffer<TraceSample>& samples);
  ~TraceWriter();  // stops, writes what is left and closes
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  void start();
  void stop();
  std::uint64_t rows() const noexcept { return rows_.load(std::memory_order_relaxed); }
  bool failed() const noexcept { return failed_.load(std::memory_order_relaxed); }  // a write failed

 private:
  void run();
  void write(const TraceSample& s);

  std::string path_;
  double period_s_;
  haptic::TripleBuffer<TraceSample>& samples_;
  std::FILE* file_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> rows_{0};
  std::atomic<bool> failed_{false};
};

}  // namespace ariadne::client
