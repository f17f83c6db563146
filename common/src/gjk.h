#pragma once
// Whether two convex solids overlap, by GJK on their support functions: spheres, boxes and
// cylinders in any pose, and triangles (a mesh's, in world coordinates). FCL's narrow phase
// answers the same for the pairs the closed forms of primitive_tests.h do not cover, but
// allocates on every call; this allocates nothing and never throws, so the 1 kHz loop may ask.
// Touching counts as overlapping, as in FCL (within 1e-9 of the shapes' size), and so does a
// pair GJK has not separated within its iterations: a contact proxy may stop early, never late.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "primitive_tests.h"

namespace ariadne::gjk {

// A convex shape as GJK sees it: a placed primitive, or a triangle.
struct Convex {
  const primitive::Solid* solid = nullptr;  // or, with solid null, the triangle below
  Eigen::Vector3d tri[3];

  Eigen::Vector3d centre() const noexcept {
    return solid ? Eigen::Vector3d(solid->pose.translation()) : Eigen::Vector3d((tri[0] + tri[1] + tri[2]) / 3);
  }
  // The shape's point farthest along d (d need not be unit).
  Eigen::Vector3d support(const Eigen::Vector3d& d) const noexcept {
    if (!solid) {
      const double a = tri[0].dot(d), b = tri[1].dot(d), c = tri[2].dot(d);
      return a >= b && a >= c ? tri[0] : b >= c ? tri[1] : tri[2];
    }
    const primitive::Solid& s = *solid;
    const Eigen::Vector3d c = s.pose.translation();
    switch (s.kind) {
      case primitive::Kind::Sphere: {
        const double n = d.norm();
        return n > 0 ? Eigen::Vector3d(c + d * (s.r / n)) : c;
      }
      case primitive::Kind::Box: {
        const Eigen::Vector3d l = s.inverse.linear() * d;
        const Eigen::Vector3d corner(l.x() >= 0 ? s.half.x() : -s.half.x(), l.y() >= 0 ? s.half.y() : -s.half.y(),
                                     l.z() >= 0 ? s.half.z() : -s.half.z());
        return c + s.pose.linear() * corner;
      }
      case primitive::Kind::Cylinder: {  // axis along its local z
        const Eigen::Vector3d l = s.inverse.linear() * d;
        const double radial = std::hypot(l.x(), l.y());
        Eigen::Vector3d p(0, 0, l.z() >= 0 ? s.half_length : -s.half_length);
        if (radial > 0) {
          p.x() = l.x() * s.r / radial;
          p.y() = l.y() * s.r / radial;
        }
        return c + s.pose.linear() * p;
      }
      case primitive::Kind::None: break;
    }
    return c;
  }
};

namespace detail {

// The simplex's nearest feature to the origin: drops the points not on it and sets d towards the
// origin from it. True when the origin is inside (or on) the simplex.
inline bool line(Eigen::Vector3d* s, int& n, Eigen::Vector3d& d) noexcept {
  const Eigen::Vector3d a = s[1], b = s[0];  // a: the newest point
  const Eigen::Vector3d ab = b - a, ao = -a;
  if (ab.dot(ao) > 0) {
    d = ab.cross(ao).cross(ab);
    if (d.squaredNorm() <= 1e-30 * ab.squaredNorm() * ao.squaredNorm()) return true;  // the origin on the segment
  } else {
    s[0] = a;
    n = 1;
    d = ao;
  }
  return false;
}

inline bool triangle(Eigen::Vector3d* s, int& n, Eigen::Vector3d& d) noexcept {
  const Eigen::Vector3d a = s[2], b = s[1], c = s[0];
  const Eigen::Vector3d ab = b - a, ac = c - a, ao = -a;
  const Eigen::Vector3d abc = ab.cross(ac);
  if (abc.cross(ac).dot(ao) > 0) {
    if (ac.dot(ao) > 0) {
      s[0] = c;
      s[1] = a;
      n = 2;
      d = ac.cross(ao).cross(ac);
      return d.squaredNorm() <= 1e-30 * ac.squaredNorm() * ao.squaredNorm();
    }
    s[0] = b;
    s[1] = a;
    n = 2;
    return line(s, n, d);
  }
  if (ab.cross(abc).dot(ao) > 0) {
    s[0] = b;
    s[1] = a;
    n = 2;
    return line(s, n, d);
  }
  const double side = abc.dot(ao);
  if (std::fabs(side) <= 1e-15 * abc.norm() * (a.norm() + 1e-300)) return true;  // the origin in the triangle
  if (side > 0) {
    d = abc;
  } else {  // keep the winding so that the newest face's normal points at the origin
    s[0] = b;
    s[1] = c;
    d = -abc;
  }
  return false;
}

inline bool tetrahedron(Eigen::Vector3d* s, int& n, Eigen::Vector3d& d) noexcept {
  const Eigen::Vector3d a = s[3], b = s[2], c = s[1], e = s[0];
  const Eigen::Vector3d ao = -a;
  // The face a, p, q (normal (p - a) × (q - a), outward), when the origin lies in front of it.
  const auto face = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q, bool& inside) {
    if ((p - a).cross(q - a).dot(ao) <= 0) return false;
    s[0] = q;
    s[1] = p;
    s[2] = a;
    n = 3;
    inside = triangle(s, n, d);
    return true;
  };
  bool inside = true;  // behind all three faces that meet at a
  if (!face(b, c, inside) && !face(c, e, inside)) face(e, b, inside);
  return inside;
}

// True unless descent proves the origin outside the difference (a positive lower bound on the
// distance) within its iterations.
template <class Support>
bool nearerThanDescentCanTell(const Support& support, Eigen::Vector3d x) noexcept {
  const double scale = std::max(x.norm(), 1e-12);
  for (int it = 0; it < 256; ++it) {
    const double len = x.norm();
    if (len <= 1e-9 * scale) return true;  // the origin is in (or on) the difference
    const Eigen::Vector3d s = support(-x);
    // s is the difference's point least far along x, so every point y of it has |y| >= y·x/|x| >= this.
    const double lower = s.dot(x) / len;
    if (lower > 1e-9 * scale) return false;
    const Eigen::Vector3d step = s - x;
    const double gap = -x.dot(step), step2 = step.squaredNorm();
    if (gap <= 0 || step2 <= 0) return len <= 1e-9 * scale;  // x is the nearest point
    x += std::min(1.0, gap / step2) * step;
  }
  return true;
}

}  // namespace detail

inline bool overlap(const Convex& a, const Convex& b) noexcept {
  constexpr int kIterations = 48;
  const auto support = [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(a.support(d) - b.support(-d)); };
  Eigen::Vector3d d = b.centre() - a.centre();
  if (d.squaredNorm() <= 0) d = Eigen::Vector3d::UnitX();
  Eigen::Vector3d s[4];
  int n = 0;
  s[n++] = support(d);
  d = -s[0];
  for (int it = 0; it < kIterations; ++it) {
    if (d.squaredNorm() <= 0) return true;  // the origin on the simplex: touching
    const Eigen::Vector3d w = support(d);
    if (w.dot(d) < 0) return false;  // the difference ends before the origin: separated
    // No progress along d: the simplex's feature is the difference's nearest to the origin (d is
    // perpendicular to it), and how far it lies from the origin decides. Without this, a pair a
    // fraction of a millimetre apart could cycle until the iterations ran out.
    const double dn = d.norm();
    const double feature = s[0].dot(d) / dn;  // minus the origin's distance from that feature
    const double tolerance = 1e-9 * std::max({w.norm(), s[0].norm(), 1e-12});
    if (w.dot(d) / dn - feature <= tolerance) return -feature <= tolerance;
    s[n++] = w;
    bool inside = false;
    if (n == 2) inside = detail::line(s, n, d);
    else if (n == 3) inside = detail::triangle(s, n, d);
    else inside = detail::tetrahedron(s, n, d);
    if (inside) return true;
  }
  // The boolean simplex can cycle when the pair is a fraction of a millimetre apart: settle it
  // by descent on the difference instead (Frank–Wolfe with exact line search), whose every step
  // keeps x in the difference (|x| bounds the distance from above) and whose support point against
  // x bounds it from below.
  return detail::nearerThanDescentCanTell(support, s[0]);
}

}  // namespace ariadne::gjk
