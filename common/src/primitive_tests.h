#pragma once
// Exact overlap tests of the primitive pairs the scenes use most (a sphere, box or upright
// cylinder robot part against a box or sphere obstacle part), in closed form. FCL's narrow
// phase answers the same questions but allocates on every hit, which the 1 kHz loop must not.
// Touching counts as overlapping, as in FCL. Allocation-free, noexcept.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace ariadne::primitive {

enum class Kind { None, Sphere, Box, Cylinder };

// A primitive placed in the world: its pose and its half sizes (box: half extents; sphere:
// radius in r; cylinder: radius r and half length along its local z).
struct Solid {
  Kind kind = Kind::None;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d inverse = Eigen::Isometry3d::Identity();  // of pose: kept with it by setPose
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  double r = 0, half_length = 0;

  void setPose(const Eigen::Isometry3d& T) noexcept {
    pose = T;
    inverse = T.inverse(Eigen::Isometry);
  }
  // The same orientation at another position: what placing a robot part does, per query.
  void moveTo(const Eigen::Vector3d& t) noexcept {
    pose.translation() = t;
    inverse.translation().noalias() = -(inverse.linear() * t);
  }
  Eigen::Vector3d toLocal(const Eigen::Vector3d& p) const noexcept { return inverse * p; }
};

// The box's point nearest to world point p, and its squared distance.
inline double boxPointDistance2(const Solid& box, const Eigen::Vector3d& p) noexcept {
  const Eigen::Vector3d local = box.toLocal(p);
  const Eigen::Vector3d clamped = local.cwiseMax(-box.half).cwiseMin(box.half);
  return (local - clamped).squaredNorm();
}

inline bool sphereBox(const Solid& s, const Solid& box) noexcept {
  return boxPointDistance2(box, s.pose.translation()) <= s.r * s.r;
}

inline bool sphereSphere(const Solid& a, const Solid& b) noexcept {
  const double r = a.r + b.r;
  return (a.pose.translation() - b.pose.translation()).squaredNorm() <= r * r;
}

// Separating axis test over the 15 axes of two oriented boxes.
inline bool boxBox(const Solid& a, const Solid& b) noexcept {
  const Eigen::Matrix3d A = a.pose.linear(), B = b.pose.linear();
  const Eigen::Matrix3d R = A.transpose() * B;  // b's axes in a's frame
  const Eigen::Vector3d t = A.transpose() * (b.pose.translation() - a.pose.translation());
  constexpr double kEps = 1e-12;  // parallel edges make cross-product axes vanish
  Eigen::Matrix3d absR;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) absR(i, j) = std::fabs(R(i, j)) + kEps;
  for (int i = 0; i < 3; ++i)
    if (std::fabs(t[i]) > a.half[i] + b.half.dot(absR.row(i))) return false;
  for (int j = 0; j < 3; ++j)
    if (std::fabs(t.dot(R.col(j))) > a.half.dot(absR.col(j)) + b.half[j]) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = a.half[i1] * absR(i2, j) + a.half[i2] * absR(i1, j);
      const double rb = b.half[j1] * absR(i, j2) + b.half[j2] * absR(i, j1);
      if (std::fabs(t[i2] * R(i1, j) - t[i1] * R(i2, j)) > ra + rb) return false;
    }
  return true;
}

// A cylinder whose axis is the world z axis against a box rotated about z only (its local z is
// the world's): the z intervals overlap and the disc meets the rectangle in x, y. Returns false
// in `handled` for any other pose, which the caller hands to FCL.
inline bool uprightCylinderBox(const Solid& c, const Solid& box, bool& handled) noexcept {
  const Eigen::Vector3d cz = c.pose.linear().col(2), bz = box.pose.linear().col(2);
  handled = std::fabs(std::fabs(cz.z()) - 1) < 1e-12 && std::fabs(std::fabs(bz.z()) - 1) < 1e-12;
  if (!handled) return false;
  if (std::fabs(c.pose.translation().z() - box.pose.translation().z()) > c.half_length + box.half.z()) return false;
  const Eigen::Vector3d local = box.toLocal(c.pose.translation());
  const double dx = local.x() - std::clamp(local.x(), -box.half.x(), box.half.x());
  const double dy = local.y() - std::clamp(local.y(), -box.half.y(), box.half.y());
  return dx * dx + dy * dy <= c.r * c.r;
}

// The squared distance from p to the triangle abc (Ericson, Real-Time Collision Detection 5.1.5:
// the Voronoi region of p decides the nearest feature).
inline double pointTriangleDistance2(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     const Eigen::Vector3d& c) noexcept {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - ab * (d1 / (d1 - d3))).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - ac * (d2 / (d2 - d6))).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).squaredNorm();
  const double denom = 1 / (va + vb + vc);
  return (ap - ab * (vb * denom) - ac * (vc * denom)).squaredNorm();
}

// Whether a and b overlap, with `handled` false where no closed form applies.
inline bool overlap(const Solid& a, const Solid& b, bool& handled) noexcept {
  handled = true;
  const Solid* s = &a;
  const Solid* o = &b;
  if (o->kind == Kind::Sphere && s->kind != Kind::Sphere) std::swap(s, o);  // the sphere first
  if (s->kind == Kind::Sphere && o->kind == Kind::Sphere) return sphereSphere(*s, *o);
  if (s->kind == Kind::Sphere && o->kind == Kind::Box) return sphereBox(*s, *o);
  if (a.kind == Kind::Box && b.kind == Kind::Box) return boxBox(a, b);
  if (a.kind == Kind::Cylinder && b.kind == Kind::Box) return uprightCylinderBox(a, b, handled);
  if (a.kind == Kind::Box && b.kind == Kind::Cylinder) return uprightCylinderBox(b, a, handled);
  handled = false;
  return false;
}

}  // namespace ariadne::primitive
