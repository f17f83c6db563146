#pragma once
// The four haptic primitives of section 2 of "Haptic Guidance using Primitives for the Execution
// of Virtual Robotic Tasks", plus velocity damping. Pure functions of fixed-size vectors: no
// allocation, no lock, no throw; safe on the 1 kHz path.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace ariadne::guidance {

using Vec3 = Eigen::Vector3d;

// Eq. 1: a constant force k_d·u_d while the user is in the region R (the caller decides membership).
inline Vec3 directedForce(bool inRegion, const Vec3& u_d, double k_d) noexcept {
  return inRegion ? Vec3(k_d * u_d) : Vec3::Zero();
}

// Eq. 2: spring k_t·v_t towards point p, felt within the influence radius r_t.
inline Vec3 pointAttraction(const Vec3& q, const Vec3& p, double k_t, double r_t) noexcept {
  const Vec3 v_t = p - q;
  return v_t.norm() <= r_t ? Vec3(k_t * v_t) : Vec3::Zero();
}

// Where q projects on segment [a, b]: L is the normalised length of the paper (0 at a, 1 at b,
// outside [0, 1] beyond the ends); `closest` is the nearest point of the segment.
struct SegmentProjection {
  double L = 0;
  Vec3 closest = Vec3::Zero();
};
inline SegmentProjection projectOnSegment(const Vec3& q, const Vec3& a, const Vec3& b) noexcept {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  SegmentProjection p;
  p.L = len2 > 0 ? (q - a).dot(ab) / len2 : 0.0;
  p.closest = a + std::clamp(p.L, 0.0, 1.0) * ab;
  return p;
}

// Eq. 3: spring k_f·v_f towards the orthogonal projection of q on the segment, within r_f.
inline Vec3 segmentAttraction(const Vec3& q, const Vec3& a, const Vec3& b, double k_f, double r_f) noexcept {
  const Vec3 v_f = projectOnSegment(q, a, b).closest - q;
  return v_f.norm() <= r_f ? Vec3(k_f * v_f) : Vec3::Zero();
}

// Eq. 4: the attracting ball: nothing inside the inner ball B_i, a constant pull k_b between the
// balls, and beyond the outer ball B_e a spring on top: [k_b + k_o(‖v_b‖ − r_i)]. (The paper
// writes r_i in the last case; we keep it, so the force jumps by k_o(r_e − r_i) at r_e, as printed.)
inline Vec3 attractingBall(const Vec3& q, const Vec3& centre, double r_i, double r_e, double k_b, double k_o) noexcept {
  const Vec3 v_b = centre - q;
  const double d = v_b.norm();
  if (d < r_i || d <= 0) return Vec3::Zero();
  const Vec3 u = v_b / d;
  if (d < r_e) return k_b * u;
  return (k_b + k_o * (d - r_i)) * u;
}

// Viscous damping: opposes the velocity.
inline Vec3 damping(const Vec3& v, double k_v) noexcept { return -k_v * v; }

// The share of a directed force left at speed `along` its direction: 1 up to v_g, falling
// linearly to 0 at twice it, so that the pull does not carry the hand on faster than a person
// moves. Any speed backwards leaves it whole.
inline double speedFade(double along, double v_g) noexcept { return std::clamp(2.0 - along / v_g, 0.0, 1.0); }

}  // namespace ariadne::guidance
