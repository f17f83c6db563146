#pragma once
// The deterministic sampling sequence of Rosell et al. (J. Intell. Robot. Syst., 2007).
// Sample k is written in base 2^d; each digit, as a d-bit column vector, is multiplied (mod 2)
// by T_d; the transformed digits, least significant first, give the per-axis cell index from the
// coarsest level down. Every prefix of 2^(d·k) samples puts exactly one sample in each level-k cell.
#include <array>
#include <cstdint>
#include <vector>

namespace ariadne::planner {

inline constexpr int kMaxSdkDim = 6;
using CellIndex = std::array<std::uint32_t, kMaxSdkDim>;

class SdkSequence {
 public:
  // d in [1, 6]: T_1 = [1], T_2, T_3 as in the paper; a composite d the Kronecker product of its
  // prime factors' matrices (T_4 = T_2 ⊗ T_2, T_6 = T_2 ⊗ T_3); a prime p > 3 the top-left p×p of
  // T_(p+1) (T_5 of T_6), as Kautham's sampler builds them. Throws std::invalid_argument otherwise.
  explicit SdkSequence(int d);

  int dim() const noexcept { return d_; }
  // The d×d binary matrix T_d, row-major.
  const std::vector<std::uint8_t>& matrix() const noexcept { return T_; }
  // Per-axis index of the level-`level` cell that holds sample k; d·level must not exceed 63.
  CellIndex cellIndex(std::uint64_t k, int level) const noexcept;
  // Sample k as a point of [0,1)^d: the centre of its level-`level` cell.
  std::array<double, kMaxSdkDim> point(std::uint64_t k, int level) const noexcept;
  // The first sample that falls in a level-`level` cell (its code, < 2^(d·level)). The j-th sample
  // of that cell is code + j·2^(d·level).
  std::uint64_t firstSample(const CellIndex& idx, int level) const noexcept;
  // Which child (bit a = half along axis a) receives samples whose next base-2^d digit is `digit`.
  unsigned childOfDigit(unsigned digit) const noexcept { return forward_[digit & 63u]; }

 private:
  int d_;
  std::vector<std::uint8_t> T_;
  std::array<std::uint8_t, 64> forward_{};  // digit -> transformed digit
  std::array<std::uint8_t, 64> inverse_{};  // transformed digit -> digit
};

}  // namespace ariadne::planner
