#include "ariadne/planner/decomposition.h"

#include <algorithm>
#include <atomic>
#include <thread>
#include <bit>
#include <cmath>

namespace ariadne::planner {

const char* toString(PlanStatus s) noexcept {
  switch (s) {
    case PlanStatus::Solved: return "solved";
    case PlanStatus::NoChannel: return "no-channel";
    case PlanStatus::InvalidQuery: return "invalid-query";
    case PlanStatus::TooManyCells: return "too-many-cells";
    case PlanStatus::Timeout: return "timeout";
  }
  return "?";
}

Decomposition::Decomposition(const Scene& scene)
    : dim_(scene.dim),
      periodic_(scene.periodicAxis()),
      swing_(robotSwing(scene)),
      lo_(scene.lo),
      hi_(scene.hi),
      max_depth_(scene.planner.max_depth),
      min_depth_(std::min(scene.planner.min_depth, scene.planner.max_depth)),
      obstacle_depth_(scene.planner.obstacle_depth < 0
                          ? std::max(scene.planner.max_depth - 1, 1)
                          : std::min(scene.planner.obstacle_depth, scene.planner.max_depth)),
      samples_per_cell_(scene.planner.samples_per_cell > 0 ? scene.planner.samples_per_cell : (1 << scene.dim)),
      lattice_level_(scene.planner.max_depth + 3),
      max_cells_(scene.planner.max_cells),
      delta_obstacle_(scene.planner.delta_obstacle),
      sdk_(scene.dim) {
  // Samples live on the lattice three levels below max-depth: up to 2^(3d) of them per deepest cell.
  samples_per_cell_ = std::min({samples_per_cell_, 63, 1 << std::min(3 * dim_, 30)});
  for (int l = 0; l <= max_depth_; ++l) level_size_.push_back(levelSize(l));
}

Eigen::Vector3d Decomposition::nodeSize(int level) const {
  return static_cast<std::size_t>(level) < level_size_.size() ? level_size_[static_cast<std::size_t>(level)]
                                                              : levelSize(level);
}

Eigen::Vector3d Decomposition::levelSize(int level) const {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (int a = 0; a < dim_; ++a) s[a] = (hi_[a] - lo_[a]) / static_cast<double>(std::uint64_t{1} << level);
  return s;
}

double Decomposition::halfDiagonal(int level) const { return 0.5 * nodeSize(level).norm(); }

double Decomposition::reach(int level) const {
  if (periodic_ < 0) return halfDiagonal(level);
  const Eigen::Vector3d s = nodeSize(level);
  return 0.5 * s.head<2>().norm() + swing_ * 0.5 * s[periodic_];
}

double Decomposition::distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const noexcept {
  if (periodic_ < 0) return (a - b).norm();
  const double turn = std::fabs(wrapAngle(a[periodic_] - b[periodic_]));
  return std::hypot((a - b).head<2>().norm(), swing_ * turn);
}

Eigen::Vector3d Decomposition::nodeCentre(const Node& n) const {
  Eigen::Vector3d c = lo_;
  const Eigen::Vector3d s = nodeSize(n.level);
  for (int a = 0; a < dim_; ++a) c[a] = lo_[a] + (n.idx[a] + 0.5) * s[a];
  return c;
}

bool Decomposition::sampleFree(Node& n, int j, CollisionChecker& checker, DecompositionStats& stats) const {
  const std::uint64_t bit = std::uint64_t{1} << j;
  if (n.probed & bit) return (n.free & bit) != 0;
  CellIndex idx{};
  for (int a = 0; a < dim_; ++a) idx[a] = n.idx[a];
  const std::uint64_t k = sdk_.firstSample(idx, n.level) + (static_cast<std::uint64_t>(j) << (dim_ * n.level));
  const CellIndex cell = sdk_.cellIndex(k, lattice_level_);
  Eigen::Vector3d q = lo_;
  const double cells = static_cast<double>(std::uint64_t{1} << lattice_level_);
  for (int a = 0; a < dim_; ++a) q[a] = lo_[a] + (cell[a] + 0.5) / cells * (hi_[a] - lo_[a]);
  ++stats.collision_queries;
  ++stats.samples_checked;
  const bool isFree = !checker.inCollision(q);
  n.probed |= bit;
  if (isFree) n.free |= bit;
  return isFree;
}

void Decomposition::inherit(const Node& parent, unsigned child, Node& c) const {
  const unsigned mask = (1u << dim_) - 1u;
  for (std::uint64_t rest = parent.probed; rest; rest &= rest - 1) {
    const int jp = std::countr_zero(rest);
    if (sdk_.childOfDigit(static_cast<unsigned>(jp) & mask) != child) continue;
    const int j = jp >> dim_;
    c.probed |= std::uint64_t{1} << j;
    if (parent.free & (std::uint64_t{1} << jp)) c.free |= std::uint64_t{1} << j;
  }
}

// The centre counts as one more probe (known after the clearance query), the samples as the rest.
Decomposition::Fate Decomposition::classify(Node& n, CollisionChecker& checker, DecompositionStats& stats) const {
  if (n.level < min_depth_) return Fate::Split;
  const double r = reach(n.level);
  const auto near = checker.proximity(nodeCentre(n), r);
  ++stats.distance_queries;
  n.centre = near == CollisionChecker::Proximity::Colliding ? 0 : 1;
  if (near == CollisionChecker::Proximity::Clear) {
    n.certified = true;
    return Fate::Leaf;
  }
  const int m = samples_per_cell_;
  // A cell with a forbidden centre stops at obstacle-depth: what free sliver it may hold is left
  // out, a margin of at most its half-diagonal that costs the guidance nothing.
  if (n.level >= max_depth_ || (n.centre == 0 && n.level >= obstacle_depth_)) {
    // Check only while the class (passable or C_O) is still open.
    const std::uint64_t mask = (std::uint64_t{1} << m) - 1;
    int known = std::popcount(n.probed & mask) + 1;
    int freeCount = std::popcount(n.free & mask) + n.centre;
    const double total = m + 1;
    for (int j = 0; j < m; ++j) {
      if (n.probed & (std::uint64_t{1} << j)) continue;
      if ((freeCount + (total - known)) / total < delta_obstacle_) break;  // surely C_O
      if (freeCount / total >= delta_obstacle_) break;                     // surely passable
      freeCount += sampleFree(n, j, checker, stats) ? 1 : 0;
      ++known;
    }
    return Fate::Leaf;
  }
  if (n.centre == 0) {
    ++stats.distance_queries;
    if (checker.penetrationBound(nodeCentre(n)) >= r) {
      n.blocked = true;
      return Fate::Leaf;
    }
  }
  // A free centre with the boundary within the cell's ball, or a few colliding samples that prove
  // nothing about the rest of the cell: split, unless the cap stops it here undecided.
  if (n.level < n.cap) return Fate::Split;
  n.capped = true;
  return Fate::Leaf;
}

double Decomposition::transparency(std::int32_t leaf) const {
  const Node& n = leafNode(leaf);
  if (n.certified) return 1.0;
  if (n.blocked) return 0.0;
  const std::uint64_t mask = (std::uint64_t{1} << samples_per_cell_) - 1;
  const int known = std::popcount(n.probed & mask) + (n.centre >= 0 ? 1 : 0);
  const int freeCount = std::popcount(n.free & mask) + (n.centre == 1 ? 1 : 0);
  return known > 0 ? static_cast<double>(freeCount) / known : 0.0;
}

PlanStatus Decomposition::build(std::span<CollisionChecker* const> checkers, const Termination& stop, int depth) {
  stats_ = {};
  root_cap_ = static_cast<std::uint8_t>(depth < 0 ? max_depth_ : std::clamp(depth, 0, max_depth_));
  return grow(checkers, stop, nullptr, {});
}

PlanStatus Decomposition::refine(std::span<CollisionChecker* const> checkers, std::span<const std::int32_t> leaves,
                                 const Termination& stop, int levels) {
  // In place: the refined leaves are classified again from what they know and grown below;
  // every other node stays where it is, and so does every leaf id but theirs (updateGraph). Cut
  // short, the new nodes are dropped and the refined leaves restored, so the tree and its graph
  // are as they were.
  const std::size_t size = nodes_.size();
  std::vector<std::pair<std::int32_t, Node>> saved;
  std::vector<std::pair<std::int32_t, std::int32_t>> frontier;
  for (const std::int32_t l : leaves) {
    const std::int32_t ni = leaf_node_[static_cast<std::size_t>(l)];
    Node& n = nodes_[static_cast<std::size_t>(ni)];
    if (!n.capped) continue;
    saved.emplace_back(ni, n);
    n.cap = static_cast<std::uint8_t>(std::min<int>(n.level + std::max(levels, 1), max_depth_));
    n.capped = false;
    n.centre = -1;
    n.certified = n.blocked = false;
    frontier.emplace_back(ni, kNone);
  }
  const PlanStatus s = growFrontier(checkers, stop, std::move(frontier), nullptr, {});
  if (s != PlanStatus::Solved) {
    nodes_.resize(size);
    for (const auto& [ni, n] : saved) nodes_[static_cast<std::size_t>(ni)] = n;
    return s;
  }
  std::vector<std::int32_t> refined;
  refined.reserve(saved.size());
  for (const auto& kv : saved) refined.push_back(kv.first);
  updateGraph(refined);
  return s;
}

PlanStatus Decomposition::rebuild(std::span<CollisionChecker* const> checkers,
                                  std::span<const Eigen::AlignedBox3d> changed, const Termination& stop) {
  Decomposition previous = *this;
  stats_ = {};
  return grow(checkers, stop, &previous, changed);
}

PlanStatus Decomposition::grow(std::span<CollisionChecker* const> checkers, const Termination& stop,
                               const Decomposition* previous, std::span<const Eigen::AlignedBox3d> changed) {
  nodes_.clear();
  nodes_.push_back(Node{});
  nodes_[0].cap = previous ? previous->nodes_[0].cap : root_cap_;
  const PlanStatus s = growFrontier(checkers, stop, {{0, previous ? 0 : kNone}}, previous, changed);
  if (s == PlanStatus::Solved) buildGraph();
  return s;
}

PlanStatus Decomposition::growFrontier(std::span<CollisionChecker* const> checkers, const Termination& stop,
                                       std::vector<std::pair<std::int32_t, std::int32_t>> frontier,
                                       const Decomposition* previous, std::span<const Eigen::AlignedBox3d> changed) {
  const int children = 1 << dim_;
  auto touches = [&](const Node& n) {
    const Eigen::Vector3d c = nodeCentre(n);
    const double r = halfDiagonal(n.level);
    for (const Eigen::AlignedBox3d& box : changed) {
      double d2 = 0;
      for (int a = 0; a < dim_; ++a) {
        const double e = std::max({box.min()[a] - c[a], 0.0, c[a] - box.max()[a]});
        d2 += e * e;
      }
      if (d2 <= r * r * (1 + 1e-12)) return true;
    }
    return false;
  };
  // One level at a time: (new node, matching node of the previous tree or kNone). Nodes of a
  // level are classified independently, so they are shared among the checkers' threads; children
  // are then created in order, so the tree does not depend on the thread count.
  std::vector<std::pair<std::int32_t, std::int32_t>> next;
  std::vector<std::uint8_t> split;
  std::vector<std::int32_t> oldFirst, work;
  struct alignas(64) Counters {  // one cache line per thread
    DecompositionStats s;
  };
  std::vector<Counters> local(checkers.size());
  std::atomic<bool> timedOut{false};
  while (!frontier.empty()) {
    if (stop()) return PlanStatus::Timeout;
    split.assign(frontier.size(), 0);
    oldFirst.assign(frontier.size(), kNone);
    work.clear();
    for (std::size_t k = 0; k < frontier.size(); ++k) {
      const auto [ni, oi] = frontier[k];
      if (oi != kNone) oldFirst[k] = previous->nodes_[oi].first_child;
      const Node* old = oi != kNone ? &previous->nodes_[oi] : nullptr;
      // A capped leaf whose cap was raised is classified again, from what it already knows.
      const bool uncapped = old && old->capped && old->cap > old->level;
      if (old && (changed.empty() || !touches(nodes_[ni])) && !uncapped) {
        Node& n = nodes_[ni];
        n.probed = old->probed;
        n.free = old->free;
        n.centre = old->centre;
        n.certified = old->certified;
        n.blocked = old->blocked;
        n.cap = old->cap;
        n.capped = old->capped;
        split[k] = old->first_child != kNone;
        ++stats_.cells_reused;
      } else {
        if (uncapped) {
          Node& n = nodes_[ni];
          n.probed = old->probed;
          n.free = old->free;
          n.cap = old->cap;
        }
        work.push_back(static_cast<std::int32_t>(k));  // fresh: it knows only what its parent passed on
      }
    }
    const std::size_t threads = std::min<std::size_t>(checkers.size(), 1 + work.size() / 512);
    // Contiguous shares: neighbouring nodes share cache lines, so interleaving them would make
    // the threads fight over every line they write.
    auto runShare = [&](std::size_t t) {
      const std::size_t begin = work.size() * t / threads, end = work.size() * (t + 1) / threads;
      for (std::size_t w = begin, count = 0; w < end; ++w, ++count) {
        if ((count & 255u) == 255u && (timedOut.load(std::memory_order_relaxed) || stop())) {
          timedOut = true;
          return;
        }
        const auto k = static_cast<std::size_t>(work[w]);
        split[k] = classify(nodes_[frontier[k].first], *checkers[t], local[t].s) == Fate::Split;
      }
    };
    if (threads <= 1) {
      runShare(0);
    } else {
      std::vector<std::thread> pool;
      for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(runShare, t);
      runShare(0);
      for (auto& th : pool) th.join();
    }
    if (timedOut) return PlanStatus::Timeout;
    next.clear();
    for (std::size_t k = 0; k < frontier.size(); ++k) {
      if (!split[k]) continue;
      const std::int32_t ni = frontier[k].first;
      if (static_cast<long>(nodes_.size()) + children > max_cells_) return PlanStatus::TooManyCells;
      const auto first = static_cast<std::int32_t>(nodes_.size());
      for (int c = 0; c < children; ++c) {
        Node child;
        const Node& parent = nodes_[ni];
        child.level = static_cast<std::uint8_t>(parent.level + 1);
        child.parent = ni;
        child.cap = parent.cap;
        for (int a = 0; a < dim_; ++a) child.idx[a] = 2 * parent.idx[a] + ((static_cast<unsigned>(c) >> a) & 1u);
        inherit(parent, static_cast<unsigned>(c), child);
        nodes_.push_back(child);
        next.emplace_back(first + c, oldFirst[k] == kNone ? kNone : oldFirst[k] + c);
      }
      nodes_[ni].first_child = first;
    }
    frontier.swap(next);
  }
  for (const auto& l : local) {
    stats_.distance_queries += l.s.distance_queries;
    stats_.collision_queries += l.s.collision_queries;
    stats_.samples_checked += l.s.samples_checked;
  }
  return PlanStatus::Solved;
}

std::int32_t Decomposition::locate(const Eigen::Vector3d& q) const noexcept {
  if (nodes_.empty()) return kNone;
  std::array<std::uint32_t, 3> fine{};
  const std::uint32_t cells = 1u << max_depth_;
  for (int a = 0; a < dim_; ++a) {
    const double x = a == periodic_ ? wrapAngle(q[a]) : q[a];
    if (!(x >= lo_[a] && x <= hi_[a])) return kNone;
    const double u = (x - lo_[a]) / (hi_[a] - lo_[a]) * cells;
    fine[a] = static_cast<std::uint32_t>(std::min<double>(std::floor(u), cells - 1));
  }
  std::int32_t n = 0;
  while (nodes_[n].first_child != kNone) {
    const int level = nodes_[n].level;
    unsigned c = 0;
    for (int a = 0; a < dim_; ++a) c |= ((fine[a] >> (max_depth_ - 1 - level)) & 1u) << a;
    n = nodes_[n].first_child + static_cast<std::int32_t>(c);
  }
  return nodes_[n].leaf;
}

Eigen::Vector3d Decomposition::centre(std::int32_t leaf) const { return nodeCentre(leafNode(leaf)); }
Eigen::Vector3d Decomposition::size(std::int32_t leaf) const { return nodeSize(leafNode(leaf).level); }

Cell Decomposition::cell(std::int32_t leaf) const {
  Cell c;
  c.centre = centre(leaf);
  c.size = size(leaf);
  c.transparency = transparency(leaf);
  c.level = leafNode(leaf).level;
  c.cls = c.transparency >= delta_obstacle_ ? CellClass::Free : CellClass::Obstacle;
  return c;
}

std::size_t Decomposition::memoryBytes() const noexcept {
  return nodes_.capacity() * sizeof(Node) + leaf_node_.capacity() * 4 + adj_offset_.capacity() * 4 +
         adj_.capacity() * 4 + cond_.capacity() * 8 + border_.capacity() * 8;
}

}  // namespace ariadne::planner
