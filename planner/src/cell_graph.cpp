// The cell graph of the 2^d-tree (docs/planner.md, Neighbours): faces found in the tree, the
// whole graph after a build, and only around the refined leaves after a refinement.
#include <algorithm>
#include <bit>

#include "ariadne/planner/decomposition.h"

namespace ariadne::planner {

std::int32_t Decomposition::findNode(std::int32_t from, int level,
                                     const std::array<std::uint32_t, 3>& idx) const noexcept {
  // Climb to the first ancestor whose cell contains idx, then descend towards it.
  const Node& start = nodes_[from];
  unsigned differing = 0;
  for (int a = 0; a < dim_; ++a)
    differing = std::max(differing, static_cast<unsigned>(std::bit_width(start.idx[a] ^ idx[a])));
  std::int32_t n = from;
  for (unsigned k = 0; k < differing; ++k) n = nodes_[n].parent;
  for (int k = level - static_cast<int>(differing); k < level; ++k) {
    const Node& node = nodes_[n];
    if (node.first_child == kNone) return n;
    unsigned c = 0;
    for (int a = 0; a < dim_; ++a) c |= ((idx[a] >> (level - 1 - k)) & 1u) << a;
    n = node.first_child + static_cast<std::int32_t>(c);
  }
  return n;
}

void Decomposition::gatherFace(std::int32_t n, int axis, unsigned side, std::vector<std::int32_t>& out) const {
  const Node& node = nodes_[n];
  if (node.first_child == kNone) {
    out.push_back(node.leaf);
    return;
  }
  for (int c = 0; c < (1 << dim_); ++c)
    if (((static_cast<unsigned>(c) >> axis) & 1u) == side) gatherFace(node.first_child + c, axis, side, out);
}

void Decomposition::buildGraph() {
  // Dense leaf ids in depth-first order, so neighbours in space are near in memory.
  leaf_node_.clear();
  std::vector<std::int32_t> stack{0};
  while (!stack.empty()) {
    const std::int32_t n = stack.back();
    stack.pop_back();
    Node& node = nodes_[n];
    if (node.first_child == kNone) {
      node.leaf = static_cast<std::int32_t>(leaf_node_.size());
      leaf_node_.push_back(n);
    } else {
      for (int c = (1 << dim_) - 1; c >= 0; --c) stack.push_back(node.first_child + c);
    }
  }
  const std::size_t L = leaf_node_.size();
  adj_offset_.assign(L + 1, 0);
  adj_.clear();
  cond_.clear();
  border_.assign(L, 0.0);
  std::vector<std::int32_t> face;
  for (std::size_t leaf = 0; leaf < L; ++leaf) {
    border_[leaf] = faces(static_cast<std::int32_t>(leaf), adj_, cond_, face);
    adj_offset_[leaf + 1] = static_cast<std::int32_t>(adj_.size());
  }
}

void Decomposition::updateGraph(std::span<const std::int32_t> refined) {
  // Leaves that were not refined keep their id; a refined leaf's first leaf below takes its id,
  // the others come after the last. Only the new leaves and the refined leaves' neighbours have
  // new faces; every other row is copied.
  const std::size_t before = leaf_node_.size();
  std::vector<std::uint8_t> affected(before, 0);
  std::vector<std::int32_t> stack;
  for (const std::int32_t r : refined) {
    const std::int32_t id = nodes_[r].leaf;
    for (const std::int32_t j : neighbours(id)) affected[static_cast<std::size_t>(j)] = 1;
    bool first = true;
    stack.assign(1, r);
    while (!stack.empty()) {
      const std::int32_t n = stack.back();
      stack.pop_back();
      Node& node = nodes_[n];
      if (node.first_child != kNone) {
        for (int c = (1 << dim_) - 1; c >= 0; --c) stack.push_back(node.first_child + c);
        continue;
      }
      if (first) {
        node.leaf = id;
        leaf_node_[static_cast<std::size_t>(id)] = n;
        affected[static_cast<std::size_t>(id)] = 1;
        first = false;
      } else {
        node.leaf = static_cast<std::int32_t>(leaf_node_.size());
        leaf_node_.push_back(n);
        affected.push_back(1);
      }
    }
  }
  const std::size_t L = leaf_node_.size();
  std::vector<std::int32_t> offset(L + 1, 0), adj, face;
  std::vector<double> cond;
  adj.reserve(adj_.size() + 2 * dim_ * (L - before) * 4);
  cond.reserve(adj.capacity());
  border_.resize(L, 0.0);
  for (std::size_t leaf = 0; leaf < L; ++leaf) {
    if (affected[leaf]) {
      border_[leaf] = faces(static_cast<std::int32_t>(leaf), adj, cond, face);
    } else {
      adj.insert(adj.end(), adj_.begin() + adj_offset_[leaf], adj_.begin() + adj_offset_[leaf + 1]);
      cond.insert(cond.end(), cond_.begin() + adj_offset_[leaf], cond_.begin() + adj_offset_[leaf + 1]);
    }
    offset[leaf + 1] = static_cast<std::int32_t>(adj.size());
  }
  adj_offset_ = std::move(offset);
  adj_ = std::move(adj);
  cond_ = std::move(cond);
}

double Decomposition::faces(std::int32_t leaf, std::vector<std::int32_t>& adj, std::vector<double>& cond,
                            std::vector<std::int32_t>& face) const {
  const Node& n = nodes_[leaf_node_[static_cast<std::size_t>(leaf)]];
  const Eigen::Vector3d s = nodeSize(n.level);
  const std::uint32_t cells = 1u << n.level;
  double border = 0;
  for (int a = 0; a < dim_; ++a) {
    double area = 1;
    for (int b = 0; b < dim_; ++b)
      if (b != a) area *= s[b];
    for (int dir = -1; dir <= 1; dir += 2) {
      const bool edge = (dir < 0 && n.idx[a] == 0) || (dir > 0 && n.idx[a] + 1 == cells);
      auto idx = n.idx;
      if (edge && a == periodic_) {
        if (cells == 1) continue;          // the whole turn: its own neighbour
        idx[a] = dir < 0 ? cells - 1 : 0;  // across ±π
      } else if (edge) {
        border += area / (0.5 * s[a]);
        continue;
      } else {
        idx[a] = static_cast<std::uint32_t>(static_cast<std::int64_t>(idx[a]) + dir);
      }
      const std::int32_t m = findNode(leaf_node_[static_cast<std::size_t>(leaf)], n.level, idx);
      face.clear();
      if (nodes_[m].first_child == kNone) face.push_back(nodes_[m].leaf);
      else gatherFace(m, a, dir > 0 ? 0u : 1u, face);
      for (std::int32_t other : face) {
        const Node& o = nodes_[leaf_node_[static_cast<std::size_t>(other)]];
        const int deeper = std::max<int>(o.level, n.level);
        const Eigen::Vector3d fs = nodeSize(deeper);
        double shared = 1;
        for (int b = 0; b < dim_; ++b)
          if (b != a) shared *= fs[b];
        const double dist = 0.5 * (s[a] + nodeSize(o.level)[a]);
        adj.push_back(other);
        cond.push_back(shared / dist);
      }
    }
  }
  return border;
}

std::span<const std::int32_t> Decomposition::neighbours(std::int32_t leaf) const noexcept {
  return {adj_.data() + adj_offset_[leaf], adj_.data() + adj_offset_[leaf + 1]};
}

std::span<const double> Decomposition::conductances(std::int32_t leaf) const noexcept {
  return {cond_.data() + adj_offset_[leaf], cond_.data() + adj_offset_[leaf + 1]};
}

}  // namespace ariadne::planner
