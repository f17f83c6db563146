#pragma once
// A mesh obstacle's triangles in world coordinates under a tree of bounding boxes, for the
// collision queries of the 1 kHz loop: built at setup, moved with its obstacle without
// allocating, and searched with a fixed stack. Like FCL, its collision queries treat a mesh as a
// surface; a closed mesh can also say whether a point lies inside it (the planner's certificate).
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

namespace ariadne {

class TriangleTree {
 public:
  // Setup: allocates. Triangles must index existing vertices (the caller has checked).
  void build(const std::vector<Eigen::Vector3d>& vertices, const std::vector<std::array<int, 3>>& triangles,
             const Eigen::Isometry3d& pose) {
    local_ = vertices;
    closed_ = isClosed(vertices, triangles);
    tris_.clear();
    subdivide(triangles);
    world_.resize(local_.size());
    nodes_.clear();
    nodes_.reserve(2 * tris_.size() + 1);
    for (size_t k = 0; k < local_.size(); ++k) world_[k] = pose * local_[k];
    if (!tris_.empty()) {
      nodes_.emplace_back();
      split(0, 0, static_cast<int>(tris_.size()), 0);
    }
    refit();
  }
  // Real-time safe: the obstacle moved.
  void setPose(const Eigen::Isometry3d& pose) noexcept {
    for (size_t k = 0; k < local_.size(); ++k) world_[k] = pose * local_[k];
    refit();
  }
  // The triangles' world box, exact (FCL's for a mesh is a sphere's, up to √3 times wider).
  Eigen::AlignedBox3d bounds() const noexcept { return nodes_.empty() ? Eigen::AlignedBox3d() : nodes_[0].box; }
  // Whether the mesh bounds a solid: with its vertices welded by position, every edge is walked
  // by its triangles as often in one direction as in the other (no boundary).
  bool closed() const noexcept { return closed_; }
  static bool isClosed(const std::vector<Eigen::Vector3d>& vertices, const std::vector<std::array<int, 3>>& triangles);
  // Whether p lies inside a closed mesh, by the parity of a ray's crossings; a ray that grazes an
  // edge or a vertex is cast again along another direction. False for an open mesh, and when
  // every ray grazes. Real-time safe.
  bool contains(const Eigen::Vector3d& p) const noexcept {
    if (!closed_ || nodes_.empty() || !p.allFinite()) return false;
    // Directions no axis-aligned mesh edge or face is parallel to.
    const Eigen::Vector3d rays[3] = {Eigen::Vector3d(1, 0.3183098861837907, 0.1732050807568877),
                                     Eigen::Vector3d(-0.2718281828459045, 1, 0.4142135623730950),
                                     Eigen::Vector3d(0.5772156649015329, -0.6180339887498949, 1)};
    for (const Eigen::Vector3d& d : rays) {
      int crossings = 0;
      if (crossingsAlong(p, d, crossings)) return (crossings & 1) != 0;
    }
    return false;
  }
  // The distance from p to the nearest triangle, or `cap` when none is nearer. Real-time safe.
  double distance(const Eigen::Vector3d& p, double cap) const noexcept;
  // Calls f(a, b, c) for each triangle whose box meets `box`, until f returns true (then true).
  // Real-time safe.
  template <class F>
  bool any(const Eigen::AlignedBox3d& box, F&& f) const noexcept {
    return walk([&](const Eigen::AlignedBox3d& b) { return b.intersects(box); },
                [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
                  return f(a, b, c);
                });
  }

 private:
  // Counts the crossings of the ray p + t·d, t > 0, with the triangles; false when it grazes one
  // (an edge, a vertex, or the triangle's own plane), whose crossing then cannot be counted.
  bool crossingsAlong(const Eigen::Vector3d& p, const Eigen::Vector3d& d, int& crossings) const noexcept;

  // Depth first with a fixed stack: nodes whose box `enter` accepts are opened, and `leaf` is
  // called on each of their triangles until it returns true (then true). Real-time safe.
  template <class Enter, class Leaf>
  bool walk(Enter&& enter, Leaf&& leaf) const noexcept {
    if (nodes_.empty()) return false;
    int stack[kMaxDepth + 2];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[std::size_t(stack[--top])];
      if (n.box.isEmpty() || !enter(n.box)) continue;
      if (n.count == 0) {
        stack[top++] = n.left;
        stack[top++] = n.left + 1;
        continue;
      }
      for (int t = n.first; t < n.first + n.count; ++t) {
        const auto& tri = tris_[std::size_t(t)];
        if (leaf(world_[std::size_t(tri[0])], world_[std::size_t(tri[1])], world_[std::size_t(tri[2])])) return true;
      }
    }
    return false;
  }

  static constexpr int kLeaf = 4;
  static constexpr int kMaxDepth = 60;  // a leaf is made there whatever its size
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1;  // children at left and left + 1
    int first = 0, count = 0;
  };

  // Long triangles have boxes that overlap every query near them (hole3d's plate is 48
  // triangles a metre long): each is cut at its edges' midpoints into four, the same surface,
  // until its longest edge is at most a sixteenth of the mesh's extent, within a budget of 4096
  // triangles (or the mesh's own count, if more) in all.
  void subdivide(const std::vector<std::array<int, 3>>& triangles) {
    Eigen::AlignedBox3d box;
    for (const auto& v : local_) box.extend(v);
    const double target = box.isEmpty() ? 0.0 : box.diagonal().norm() / 16;
    const std::size_t budget = std::max<std::size_t>(4096, triangles.size());
    int levels = 0;  // the deepest cut the budget allows for every triangle
    while (triangles.size() << (2 * (levels + 1)) <= budget && levels < 6) ++levels;
    for (const auto& t : triangles) cut(t, levels, target);
  }
  void cut(const std::array<int, 3>& t, int levels, double target) {
    const Eigen::Vector3d a = local_[std::size_t(t[0])], b = local_[std::size_t(t[1])], c = local_[std::size_t(t[2])];
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    if (levels == 0 || !(longest > target)) {
      tris_.push_back(t);
      return;
    }
    const int ab = vertex((a + b) / 2), bc = vertex((b + c) / 2), ca = vertex((c + a) / 2);
    cut({t[0], ab, ca}, levels - 1, target);
    cut({ab, t[1], bc}, levels - 1, target);
    cut({ca, bc, t[2]}, levels - 1, target);
    cut({ab, bc, ca}, levels - 1, target);
  }
  int vertex(const Eigen::Vector3d& p) {
    local_.push_back(p);
    return static_cast<int>(local_.size() - 1);
  }
  Eigen::Vector3d centroid(const std::array<int, 3>& t) const {
    return (local_[t[0]] + local_[t[1]] + local_[t[2]]) / 3;
  }
  // Makes node `id` the root of the triangles [first, last): a leaf, or two children appended
  // after it, split at the median of the centroids along their widest axis.
  void split(int id, int first, int last, int depth) {
    if (last - first <= kLeaf || depth >= kMaxDepth) {
      nodes_[id].first = first;
      nodes_[id].count = last - first;
      return;
    }
    Eigen::AlignedBox3d c;
    for (int t = first; t < last; ++t) c.extend(centroid(tris_[t]));
    int axis = 0;
    c.sizes().maxCoeff(&axis);
    const int mid = (first + last) / 2;
    std::nth_element(tris_.begin() + first, tris_.begin() + mid, tris_.begin() + last,
                     [&](const auto& a, const auto& b) { return centroid(a)[axis] < centroid(b)[axis]; });
    const int left = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    nodes_.emplace_back();
    nodes_[id].left = left;
    split(left, first, mid, depth + 1);
    split(left + 1, mid, last, depth + 1);
  }
  // Children always come after their parent: boxes from the last node back to the root.
  void refit() noexcept {
    for (int i = static_cast<int>(nodes_.size()) - 1; i >= 0; --i) {
      Node& n = nodes_[i];
      n.box.setEmpty();
      if (n.count > 0) {
        for (int t = n.first; t < n.first + n.count; ++t)
          for (int v : tris_[t]) n.box.extend(world_[v]);
      } else {
        n.box.extend(nodes_[n.left].box);
        n.box.extend(nodes_[n.left + 1].box);
      }
    }
  }

  std::vector<Eigen::Vector3d> local_, world_;
  std::vector<std::array<int, 3>> tris_;
  std::vector<Node> nodes_;
  bool closed_ = false;
};

}  // namespace ariadne
