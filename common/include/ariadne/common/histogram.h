#pragma once
// A fixed-size histogram of durations: the loop's wake-up lateness, the link's round trips.
#include <array>
#include <cstdint>

namespace ariadne {

// Lateness of wake-ups (and round trips): 1 µs bins up to 2 ms, then 16 bins per octave (about 4 %
// wide) to beyond 30 s. Fixed size, no allocation.
class LatenessHistogram {
 public:
  static constexpr int kLinearBins = 2000;
  static constexpr int kOctaves = 24;  // 2 ms · 2^k, to beyond 30 s
  static constexpr int kPerOctave = 16;
  static constexpr int kLogBins = kOctaves * kPerOctave;
  void clear() noexcept;
  void record(std::int64_t lateness_ns) noexcept;  // negative (early) counts as 0
  void merge(const LatenessHistogram& other) noexcept;
  std::uint64_t count() const noexcept { return count_; }
  // Upper edge of the bin holding the p-quantile (0 < p <= 1), in µs; 0 when empty.
  double percentileUs(double p) const noexcept;
  double maxUs() const noexcept { return max_ns_ / 1e3; }
  // The distribution for reports: f(upper edge in µs, count) for each bin that holds a count,
  // shortest first.
  template <class F>
  void forEachBin(F&& f) const {
    for (int b = 0; b < kLinearBins + kLogBins; ++b)
      if (bins_[std::size_t(b)]) f(upperEdgeUs(b), bins_[std::size_t(b)]);
  }
  static double upperEdgeUs(int bin) noexcept;
  double meanUs() const noexcept { return count_ ? sum_ns_ / 1e3 / double(count_) : 0; }

 private:
  std::array<std::uint64_t, kLinearBins + kLogBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
  double sum_ns_ = 0;
};

}  // namespace ariadne
