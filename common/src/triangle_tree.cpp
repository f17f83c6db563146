#include "triangle_tree.h"

#include <cmath>
#include <map>
#include <utility>

#include "ariadne/common/scene.h"
#include "primitive_tests.h"

namespace ariadne {

bool TriangleTree::isClosed(const std::vector<Eigen::Vector3d>& vertices,
                            const std::vector<std::array<int, 3>>& triangles) {
  if (triangles.empty()) return false;
  // STL repeats each vertex in every facet: weld them by exact position first.
  std::map<std::array<double, 3>, int> ids;
  std::vector<int> weld(vertices.size());
  for (std::size_t k = 0; k < vertices.size(); ++k)
    weld[k] = ids.emplace(std::array<double, 3>{vertices[k].x(), vertices[k].y(), vertices[k].z()}, int(ids.size()))
                  .first->second;
  // Closed (no boundary): each edge is walked as often in one direction as in the other. Closed
  // parts that touch (hole3d's plate is four cuboids side by side) share edges and stay closed;
  // parity then counts a shared face twice, and a point inside two overlapping parts reads as
  // outside, which only withholds a certificate.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : triangles)
    for (int e = 0; e < 3; ++e) {
      const int a = weld[std::size_t(t[std::size_t(e)])], b = weld[std::size_t(t[std::size_t((e + 1) % 3)])];
      if (a == b) return false;  // a degenerate triangle
      ++directed[{a, b}];
    }
  for (const auto& [edge, n] : directed) {
    const auto back = directed.find({edge.second, edge.first});
    if (back == directed.end() || back->second != n) return false;
  }
  return true;
}

bool TriangleTree::crossingsAlong(const Eigen::Vector3d& p, const Eigen::Vector3d& d, int& crossings) const noexcept {
  const Eigen::Vector3d inv(1 / d.x(), 1 / d.y(), 1 / d.z());
  const auto meetsRay = [&](const Eigen::AlignedBox3d& box) {  // the slab test, for t >= 0
    double t0 = 0, t1 = INFINITY;
    for (int a = 0; a < 3; ++a) {
      double lo = (box.min()[a] - p[a]) * inv[a], hi = (box.max()[a] - p[a]) * inv[a];
      if (lo > hi) std::swap(lo, hi);
      t0 = std::max(t0, lo);
      t1 = std::min(t1, hi);
    }
    return t0 <= t1;
  };
  const bool grazed = walk(meetsRay, [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    const Eigen::Vector3d e1 = b - a, e2 = c - a, h = d.cross(e2), s = p - a;
    const double det = e1.dot(h), scale = e1.norm() * e2.norm();
    // Parallel to the triangle's plane: only a ray in that plane could touch it.
    if (std::fabs(det) <= 1e-12 * scale) return std::fabs(s.dot(e1.cross(e2))) <= 1e-12 * scale * (s.norm() + 1);
    const double u = s.dot(h) / det;
    const Eigen::Vector3d qv = s.cross(e1);
    const double v = d.dot(qv) / det, along = e2.dot(qv) / det;
    constexpr double kEdge = 1e-9;
    if (u < -kEdge || v < -kEdge || u + v > 1 + kEdge || along < -kEdge) return false;
    if (u < kEdge || v < kEdge || u + v > 1 - kEdge || along < kEdge) return true;  // grazes, or p is on it
    ++crossings;
    return false;
  });
  return !grazed;
}

double TriangleTree::distance(const Eigen::Vector3d& p, double cap) const noexcept {
  if (!p.allFinite()) return cap;
  double best2 = cap * cap;
  walk([&](const Eigen::AlignedBox3d& box) { return box.squaredExteriorDistance(p) < best2; },
       [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
         best2 = std::min(best2, primitive::pointTriangleDistance2(p, a, b, c));
         return false;
       });
  return std::sqrt(best2);
}

bool meshIsClosed(const Mesh& mesh) { return TriangleTree::isClosed(mesh.vertices, mesh.triangles); }

}  // namespace ariadne
