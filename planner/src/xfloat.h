#pragma once
// A double mantissa with a 64-bit binary exponent: value = m · 2^e. Harmonic potentials along a
// long corridor fall by a constant factor per cell and leave double's range (about 1e-666 at the
// start of a 19-wall maze); this type keeps double's relative precision at any magnitude.
// The mantissa is renormalised only when it leaves [2^-400, 2^400], so products of two
// mantissas never overflow and most operations cost a multiply or an add and a compare.
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace ariadne::planner {

struct XFloat {
  double m = 0.0;
  std::int64_t e = 0;

  XFloat() = default;
  XFloat(double v) : m(v), e(0) { normalise(); }  // NOLINT: implicit like a built-in number
  XFloat(double mant, std::int64_t ex) : m(mant), e(ex) { normalise(); }

  void normalise() {
    const double a = std::fabs(m);
    if (a == 0.0) {
      e = 0;
      return;
    }
    if (a > 0x1p400 || a < 0x1p-400) {
      int k = 0;
      m = std::frexp(m, &k);
      e += k;
    }
  }
  // Natural logarithm of a positive value; -inf for zero.
  double log() const { return m > 0 ? std::log(m) + static_cast<double>(e) * 0.69314718055994530942 : -INFINITY; }
  double toDouble() const { return std::ldexp(m, static_cast<int>(std::clamp<std::int64_t>(e, -4000, 4000))); }
};

inline XFloat operator*(XFloat a, XFloat b) { return XFloat(a.m * b.m, a.e + b.e); }
inline XFloat operator/(XFloat a, XFloat b) { return XFloat(a.m / b.m, a.e - b.e); }
inline XFloat operator-(XFloat a) { return XFloat{-a.m, a.e}; }
inline XFloat operator+(XFloat a, XFloat b) {
  if (a.m == 0.0) return b;
  if (b.m == 0.0) return a;
  if (a.e == b.e) return XFloat(a.m + b.m, a.e);
  // Bring both to the larger exponent; a shift past 1100 bits leaves the smaller one negligible.
  if (a.e < b.e) std::swap(a, b);
  const std::int64_t d = a.e - b.e;
  if (d > 1100) return a;
  return XFloat(a.m + std::ldexp(b.m, -static_cast<int>(d)), a.e);
}
inline XFloat operator-(XFloat a, XFloat b) { return a + (-b); }
inline XFloat& operator+=(XFloat& a, XFloat b) { return a = a + b; }
inline XFloat& operator-=(XFloat& a, XFloat b) { return a = a - b; }
inline XFloat& operator/=(XFloat& a, XFloat b) { return a = a / b; }
inline bool operator==(XFloat a, double z) { return a.m == z && z == 0.0; }  // only "is zero" is needed

inline double logOf(XFloat v) { return v.log(); }
// exp(lg), for any lg a double holds.
inline XFloat fromLog(double lg) {
  if (!(lg > -INFINITY)) return XFloat(0.0);
  const double b = lg / 0.69314718055994530942;  // in powers of two
  const double whole = std::floor(b);
  return XFloat(std::exp2(b - whole), static_cast<std::int64_t>(whole));
}
inline double logOf(double v) { return std::log(v); }
inline double logOf(long double v) { return static_cast<double>(std::log(v)); }

}  // namespace ariadne::planner
