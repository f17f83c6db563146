#include "ariadne/planner/sdk.h"

#include <stdexcept>
#include <string>

namespace ariadne::planner {
namespace {

std::vector<std::uint8_t> kron(const std::vector<std::uint8_t>& A, int na, const std::vector<std::uint8_t>& B, int nb) {
  const int n = na * nb;
  std::vector<std::uint8_t> K(static_cast<size_t>(n * n));
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < na; ++j)
      for (int k = 0; k < nb; ++k)
        for (int l = 0; l < nb; ++l) K[(i * nb + k) * n + (j * nb + l)] = A[i * na + j] & B[k * nb + l];
  return K;
}

// The top-left m×m block of the n×n matrix A.
std::vector<std::uint8_t> topLeft(const std::vector<std::uint8_t>& A, int n, int m) {
  std::vector<std::uint8_t> B(static_cast<size_t>(m * m));
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) B[i * m + j] = A[i * n + j];
  return B;
}

// Kautham's rule: T_1, T_2 and T_3 are the paper's; a composite d is the Kronecker product of
// its prime factors' matrices, smallest first (T_4 = T_2 ⊗ T_2, T_6 = T_2 ⊗ T_3); a prime p > 3
// is the top-left p×p block of T_(p+1) (T_5 of T_6), which stays invertible mod 2 because T_6 is
// block lower triangular with invertible diagonal blocks.
std::vector<std::uint8_t> matrixFor(int d) {
  if (d == 1) return {1};
  if (d == 2) return {1, 0, 1, 1};
  if (d == 3) return {1, 0, 0, 0, 1, 0, 1, 1, 1};
  int p = 2;
  while (d % p != 0) ++p;
  if (p == d) return topLeft(matrixFor(d + 1), d + 1, d);
  return kron(matrixFor(p), p, matrixFor(d / p), d / p);
}

}  // namespace

SdkSequence::SdkSequence(int d) : d_(d) {
  if (d < 1 || d > kMaxSdkDim)
    throw std::invalid_argument("SdkSequence: d must lie in [1, 6], got " + std::to_string(d));
  T_ = matrixFor(d);
  const int digits = 1 << d;
  std::array<bool, 64> seen{};
  for (int v = 0; v < digits; ++v) {
    int t = 0;
    for (int row = 0; row < d; ++row) {
      int bit = 0;
      for (int col = 0; col < d; ++col) bit ^= T_[row * d + col] & ((v >> col) & 1);
      t |= bit << row;
    }
    forward_[v] = static_cast<std::uint8_t>(t);
    if (seen[t]) throw std::logic_error("SdkSequence: T_d is singular mod 2");
    seen[t] = true;
    inverse_[t] = static_cast<std::uint8_t>(v);
  }
}

CellIndex SdkSequence::cellIndex(std::uint64_t k, int level) const noexcept {
  CellIndex idx{};
  const std::uint64_t mask = (std::uint64_t{1} << d_) - 1;
  for (int i = 0; i < level; ++i) {
    const unsigned t = forward_[(k >> (d_ * i)) & mask];
    for (int a = 0; a < d_; ++a) idx[a] = (idx[a] << 1) | ((t >> a) & 1u);
  }
  return idx;
}

std::array<double, kMaxSdkDim> SdkSequence::point(std::uint64_t k, int level) const noexcept {
  const CellIndex idx = cellIndex(k, level);
  std::array<double, kMaxSdkDim> p{};
  const double cells = static_cast<double>(std::uint64_t{1} << level);
  for (int a = 0; a < d_; ++a) p[a] = (idx[a] + 0.5) / cells;
  return p;
}

std::uint64_t SdkSequence::firstSample(const CellIndex& idx, int level) const noexcept {
  std::uint64_t k = 0;
  for (int i = 0; i < level; ++i) {
    unsigned t = 0;
    for (int a = 0; a < d_; ++a) t |= ((idx[a] >> (level - 1 - i)) & 1u) << a;
    k |= std::uint64_t{inverse_[t]} << (d_ * i);
  }
  return k;
}

}  // namespace ariadne::planner
