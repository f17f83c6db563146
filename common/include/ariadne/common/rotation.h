#pragma once
// Unit quaternions from outside (a peer's datagram, a device's reading, a hand's turn): header
// only, Eigen only, so that the device plug-ins take it without the common library.
#include <Eigen/Geometry>
#include <cmath>
#include <optional>

namespace ariadne {

// The rotation q names, normalised; nullopt for one that names none: not finite, or of a norm off
// 1 by more than `tolerance` (a peer or device that sends no unit quaternion is wrong, and
// normalising a small one would make up an orientation). stableNorm: no overflow at 1e200.
// Real-time safe.
inline std::optional<Eigen::Quaterniond> unitRotation(const Eigen::Quaterniond& q, double tolerance) noexcept {
  if (!q.coeffs().allFinite()) return std::nullopt;
  const double n = q.coeffs().stableNorm();
  if (!(std::abs(n - 1) <= tolerance)) return std::nullopt;
  Eigen::Quaterniond u = q;
  u.coeffs() /= n;
  return u;
}

}  // namespace ariadne
