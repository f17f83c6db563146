#pragma once
// Up-looking sparse LDL^T (the algorithm of T. Davis's LDL package), templated on the scalar so
// the same code runs in double, long double and XFloat. The symbolic phase (elimination tree and
// column counts) depends only on the pattern; numeric factorisation and solves reuse it.
#include <cstdint>
#include <vector>

namespace ariadne::planner {

// Symmetric matrix, upper triangle by columns (row < col), diagonal separate; already permuted.
template <class S>
struct SymmetricCsc {
  int n = 0;
  std::vector<std::int32_t> colptr, rows;  // strictly upper entries of each column
  std::vector<S> values;
  std::vector<S> diag;
};

template <class S>
class SparseLdl {
 public:
  // Returns false when a pivot is zero (the matrix is singular).
  bool factor(const SymmetricCsc<S>& A) {
    n_ = A.n;
    symbolic(A);
    return numeric(A);
  }
  // x := A^-1 x, in place; the right-hand side may use a wider scalar than the factor.
  template <class V>
  void solve(std::vector<V>& x) const {
    for (int j = 0; j < n_; ++j)
      for (std::int32_t p = Lp_[j]; p < Lp_[j + 1]; ++p) x[Li_[p]] -= V(Lx_[p]) * x[j];
    for (int j = 0; j < n_; ++j) x[j] = x[j] / V(D_[j]);
    for (int j = n_ - 1; j >= 0; --j)
      for (std::int32_t p = Lp_[j]; p < Lp_[j + 1]; ++p) x[j] -= V(Lx_[p]) * x[Li_[p]];
  }
  std::size_t nonZeros() const { return Li_.size(); }

 private:
  void symbolic(const SymmetricCsc<S>& A) {
    parent_.assign(n_, -1);
    std::vector<std::int32_t> flag(n_), lnz(n_, 0);
    for (int k = 0; k < n_; ++k) {
      flag[k] = k;
      for (std::int32_t p = A.colptr[k]; p < A.colptr[k + 1]; ++p) {
        for (std::int32_t i = A.rows[p]; flag[i] != k; i = parent_[i]) {
          if (parent_[i] == -1) parent_[i] = k;
          ++lnz[i];
          flag[i] = k;
        }
      }
    }
    Lp_.assign(n_ + 1, 0);
    for (int k = 0; k < n_; ++k) Lp_[k + 1] = Lp_[k] + lnz[k];
    Li_.assign(Lp_[n_], 0);
    Lx_.assign(Lp_[n_], S(0.0));
    D_.assign(n_, S(0.0));
  }

  bool numeric(const SymmetricCsc<S>& A) {
    std::vector<S> y(n_, S(0.0));
    std::vector<std::int32_t> pattern(n_), flag(n_), lnz(n_, 0);
    for (int k = 0; k < n_; ++k) {
      y[k] = S(0.0);
      int top = n_;
      flag[k] = k;
      lnz[k] = 0;
      for (std::int32_t p = A.colptr[k]; p < A.colptr[k + 1]; ++p) {
        std::int32_t i = A.rows[p];
        y[i] += A.values[p];
        int len = 0;
        for (; flag[i] != k; i = parent_[i]) {
          pattern[len++] = i;
          flag[i] = k;
        }
        while (len > 0) pattern[--top] = pattern[--len];
      }
      S d = A.diag[k];
      for (; top < n_; ++top) {
        const std::int32_t i = pattern[top];
        const S yi = y[i];
        y[i] = S(0.0);
        const std::int32_t end = Lp_[i] + lnz[i];
        for (std::int32_t p = Lp_[i]; p < end; ++p) y[Li_[p]] -= Lx_[p] * yi;
        const S lki = yi / D_[i];
        d -= lki * yi;
        Li_[end] = k;
        Lx_[end] = lki;
        ++lnz[i];
      }
      if (d == 0.0) return false;
      D_[k] = d;
    }
    return true;
  }

  int n_ = 0;
  std::vector<std::int32_t> parent_, Lp_, Li_;
  std::vector<S> Lx_, D_;
};

}  // namespace ariadne::planner
