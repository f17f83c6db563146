#include "ariadne/common/histogram.h"

#include <algorithm>
#include <cmath>

namespace ariadne {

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

double LatenessHistogram::upperEdgeUs(int b) noexcept {
  if (b < kLinearBins) return double(b + 1);
  // Sub-bin `sub` of octave k.
  const int k = (b - kLinearBins) / kPerOctave, sub = (b - kLinearBins) % kPerOctave;
  return double(kLinearBins) * std::ldexp(1.0, k) * (1.0 + double(sub + 1) / kPerOctave);
}

double LatenessHistogram::percentileUs(double p) const noexcept {
  if (count_ == 0 || !(p > 0)) return 0;
  const auto need = static_cast<std::uint64_t>(std::ceil(std::min(p, 1.0) * double(count_)));
  std::uint64_t seen = 0;
  for (int b = 0; b < kLinearBins + kLogBins; ++b) {
    seen += bins_[b];
    if (seen >= need) return std::min(upperEdgeUs(b), maxUs());
  }
  return maxUs();
}

}  // namespace ariadne
