// The simulated person's view (operator.h): the grid, how each cell is seen from the scene's
// exact geometry, the ways between cells, and the distances to the goal along them. Setup code:
// it allocates and runs once per scene, goal or moved obstacle.
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "ariadne/common/collision.h"
#include "ariadne/haptic/operator.h"

namespace ariadne::haptic {

namespace {

using Heap =
    std::priority_queue<std::pair<double, std::int32_t>, std::vector<std::pair<double, std::int32_t>>, std::greater<>>;

constexpr double kInf = std::numeric_limits<double>::infinity();
// How much longer a step counts into a point with no clearance left, against one that keeps the margin.
constexpr double kTightCost = 8.0;

}  // namespace

Eigen::Vector3i SimulatedOperator::coords(std::int32_t i) const noexcept {
  return Eigen::Vector3i(i % n_[0], i / n_[0] % n_[1], i / (n_[0] * n_[1]));
}

std::int32_t SimulatedOperator::nodeAt(const Eigen::Vector3i& c) const noexcept {
  for (int a = 0; a < 3; ++a)
    if (c[a] < 0 || c[a] >= n_[a]) return -1;
  return c[0] + n_[0] * (c[1] + n_[1] * c[2]);
}

void SimulatedOperator::nodesWithin(std::int32_t i, int r, std::vector<std::int32_t>& out) const {
  out.clear();
  const Eigen::Vector3i ci = coords(i);
  for (int dz = (dim_ == 3 ? -r : 0); dz <= (dim_ == 3 ? r : 0); ++dz)
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const std::int32_t j = nodeAt(ci + Eigen::Vector3i(dx, dy, dz));
        if (j >= 0) out.push_back(j);
      }
}

// The grid of the person's view: square cells, grid_2d or grid_3d of them along the longest axis.
double SimulatedOperator::layOutGrid(const Scene& scene) {
  double longest = 0;
  for (int a = 0; a < dim_; ++a) longest = std::max(longest, scene.hi[a] - scene.lo[a]);
  const double h = longest / (dim_ == 2 ? p_.grid_2d : p_.grid_3d);
  for (int a = 0; a < 3; ++a) {
    n_[a] = a < dim_ ? std::max(1, int(std::lround((scene.hi[a] - scene.lo[a]) / h))) : 1;
    cell_size_[a] = a < dim_ ? (scene.hi[a] - scene.lo[a]) / n_[a] : 1.0;
  }
  for (int dz = (dim_ == 3 ? -1 : 0); dz <= (dim_ == 3 ? 1 : 0); ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) {
          offsets_.emplace_back(dx, dy, dz);
          offset_index_.push_back(dx + n_[0] * (dy + n_[1] * dz));
        }
  return h;
}

// Each grid cell's point: its centre when nothing is within half its diagonal, else the free one
// of per_axis^dim samples spread over it that lies farthest from the colliding ones (none free:
// the cell is blocked, clearance -1).
void SimulatedOperator::lookAtCells(const Scene& scene, CollisionChecker& checker, int per_axis, double h) {
  const double halfDiagonal = 0.5 * h * std::sqrt(double(dim_)) * 1.0001;
  rep_.assign(std::size_t(nodeCount()), Vec3::Zero());
  clr_.assign(std::size_t(nodeCount()), -1.f);
  open_.assign(std::size_t(nodeCount()), 0);
  const int nz = dim_ == 3 ? per_axis : 1;
  std::vector<std::pair<Vec3, bool>> samples;
  for (std::int32_t i = 0; i < nodeCount(); ++i) {
    const Vec3 c = nodePoint(i);
    rep_[std::size_t(i)] = c;
    if (checker.proximity(c, halfDiagonal) == CollisionChecker::Proximity::Clear && scene.inBounds(c)) {
      clr_[std::size_t(i)] = float(halfDiagonal);  // a lower bound; spreadClearances() refines it
      open_[std::size_t(i)] = 1;
      continue;
    }
    // The samples are checked for collision only (cheap); the cell is seen at the free one
    // farthest from every colliding one (the middle of a passage through it), and one exact
    // distance is asked there.
    samples.clear();
    for (int sz = 0; sz < nz; ++sz)
      for (int sy = 0; sy < per_axis; ++sy)
        for (int sx = 0; sx < per_axis; ++sx) {
          Vec3 q = c;
          const int sidx[3] = {sx, sy, sz};
          for (int a = 0; a < dim_; ++a) q[a] += ((sidx[a] + 0.5) / per_axis - 0.5) * cell_size_[a];
          if (per_axis == 1) q = c;
          samples.push_back({q, scene.inBounds(q) && !checker.inCollision(q)});
        }
    double best = -1;
    for (const auto& [q, free] : samples) {
      if (!free) continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& [o, other] : samples)
        if (!other) nearest = std::min(nearest, (o - q).squaredNorm());
      if (nearest > best) {
        best = nearest;
        rep_[std::size_t(i)] = q;
      }
    }
    if (best >= 0) {
      const double d = checker.clearance(rep_[std::size_t(i)]);
      if (d > 0) clr_[std::size_t(i)] = float(d);
    }
  }
}

// Whether the robot can move straight from a to b: collision checks every `step` along it (the
// resolution the person sees at; the callers certify what two clearance balls hold first).
bool SimulatedOperator::segmentFree(CollisionChecker& checker, const Vec3& a, const Vec3& b, double step) {
  const double len = (b - a).norm();
  const int n = std::max(1, int(std::ceil(len / step)));
  for (int k = 0; k <= n; ++k)
    if (checker.inCollision(a + (b - a) * (double(k) / n))) return false;
  return true;
}

// Per node, the neighbours it can move to in a straight line.
void SimulatedOperator::findWays(CollisionChecker& checker, double step) {
  ways_.assign(std::size_t(nodeCount()), 0);
  for (std::int32_t i = 0; i < nodeCount(); ++i) {
    if (clr_[std::size_t(i)] < 0) continue;
    const Eigen::Vector3i ci = coords(i);
    for (std::size_t o = 0; o < offsets_.size(); ++o) {
      const std::int32_t j = nodeAt(ci + offsets_[o]);
      if (j < 0 || clr_[std::size_t(j)] < 0) continue;
      if (j < i) {  // already decided from j's side
        const auto back = std::size_t(std::find(offsets_.begin(), offsets_.end(), Eigen::Vector3i(-offsets_[o])) -
                                      offsets_.begin());
        if (ways_[std::size_t(j)] >> back & 1u) ways_[std::size_t(i)] |= 1u << o;
        continue;
      }
      // Two clearance balls that together span the step hold it (an open cell's is half its
      // diagonal); only the rest ask the checker.
      const double len = (rep_[std::size_t(i)] - rep_[std::size_t(j)]).norm();
      const bool free = double(clr_[std::size_t(i)]) + double(clr_[std::size_t(j)]) >= len ||
                        segmentFree(checker, rep_[std::size_t(i)], rep_[std::size_t(j)], step);
      if (free) ways_[std::size_t(i)] |= 1u << o;
    }
  }
}

// Dijkstra from every node with a finite dist, along the ways: the step to neighbour j costs its
// length times weight(j); parent (if set) gets each node's predecessor. `any_way` relaxes over
// every neighbour instead (for distances that need no straight way, like a distance transform).
template <class Usable, class Weight>
void SimulatedOperator::relax(std::vector<double>& dist, std::vector<std::int32_t>* parent, const Usable& usable,
                              const Weight& weight, bool any_way) const {
  Heap open;
  for (std::int32_t i = 0; i < nodeCount(); ++i)
    if (std::isfinite(dist[std::size_t(i)])) open.emplace(dist[std::size_t(i)], i);
  while (!open.empty()) {
    auto [d, i] = open.top();
    open.pop();
    if (d > dist[std::size_t(i)]) continue;
    const Eigen::Vector3i ci = coords(i);
    for (std::size_t o = 0; o < offsets_.size(); ++o) {
      const std::int32_t j = nodeAt(ci + offsets_[o]);
      if (j < 0 || !usable(j) || (!any_way && !(ways_[std::size_t(i)] >> o & 1u))) continue;
      const double nd = d + (rep_[std::size_t(j)] - rep_[std::size_t(i)]).norm() * weight(j);
      if (nd >= dist[std::size_t(j)]) continue;
      dist[std::size_t(j)] = nd;
      if (parent) (*parent)[std::size_t(j)] = i;
      open.emplace(nd, j);
    }
  }
}

// Clearance is 1-Lipschitz: an open cell's is at most a measured one plus the distance to it.
void SimulatedOperator::spreadClearances() {
  std::vector<double> c(std::size_t(nodeCount()), kInf);
  for (std::int32_t i = 0; i < nodeCount(); ++i)
    if (!open_[std::size_t(i)]) c[std::size_t(i)] = std::max(0.f, clr_[std::size_t(i)]);
  relax(
      c, nullptr, [&](std::int32_t j) { return open_[std::size_t(j)] != 0; }, [](std::int32_t) { return 1.0; }, true);
  for (std::int32_t i = 0; i < nodeCount(); ++i)
    if (open_[std::size_t(i)]) clr_[std::size_t(i)] = float(std::max(double(clr_[std::size_t(i)]), c[std::size_t(i)]));
}

// The width of the way (what the steering law needs) is that of the corridor the point lies in,
// not its distance to the nearest wall: twice the largest clearance within three grid steps.
void SimulatedOperator::measureWidths() {
  width_.assign(std::size_t(nodeCount()), 0.f);
  std::vector<std::int32_t> near;
  for (std::int32_t i = 0; i < nodeCount(); ++i) {
    if (clr_[std::size_t(i)] < 0) continue;
    nodesWithin(i, 3, near);
    float best = 0;
    for (const std::int32_t j : near) best = std::max(best, clr_[std::size_t(j)]);
    width_[std::size_t(i)] = std::isfinite(best) ? 2 * best : 1e3f;  // no obstacle at all: no limit
  }
}

// Distance to the goal along the ways, from the nodes near the goal that see it; next_ leads
// down it, at_goal_ marks those nodes. A step into a node that keeps less than `margin` from
// the obstacles counts as longer (people keep off walls where the way allows, and take a
// passage narrower than that through its middle), and so, with wall_aversion, does any step
// near a wall.
std::vector<double> SimulatedOperator::distancesToGoal(const Scene& scene, CollisionChecker& checker, double margin,
                                                       double h) {
  next_.assign(std::size_t(nodeCount()), -1);
  at_goal_.assign(std::size_t(nodeCount()), 0);
  std::vector<double> toGoal(std::size_t(nodeCount()), kInf);
  const std::int32_t goalNode = node(scene.goal);
  if (goalNode >= 0) {
    std::vector<std::int32_t> near;
    nodesWithin(goalNode, 3, near);
    for (const std::int32_t j : near)
      if (clr_[std::size_t(j)] >= 0 && segmentFree(checker, rep_[std::size_t(j)], scene.goal, h / 32)) {
        toGoal[std::size_t(j)] = (rep_[std::size_t(j)] - scene.goal).norm();
        at_goal_[std::size_t(j)] = 1;
      }
  }
  auto weight = [&](std::int32_t j) {
    const double c = std::max(0.0, double(clr_[std::size_t(j)]));
    const double tight = margin > 0 ? std::max(0.0, 1.0 - c / margin) : 0.0;
    return 1.0 + kTightCost * tight + p_.wall_aversion * h / std::max(c, h / 2);
  };
  relax(
      toGoal, &next_, [&](std::int32_t j) { return clr_[std::size_t(j)] >= 0; }, weight, false);
  return toGoal;
}

// Links between nodes on the map (those that reach the goal), for the choice of way at each step.
void SimulatedOperator::linkMap(const std::vector<double>& toGoal) {
  links_.assign(std::size_t(nodeCount()), 0);
  to_goal_.assign(std::size_t(nodeCount()), std::numeric_limits<float>::infinity());
  for (std::int32_t i = 0; i < nodeCount(); ++i) {
    if (!std::isfinite(toGoal[std::size_t(i)])) continue;
    to_goal_[std::size_t(i)] = float(toGoal[std::size_t(i)]);
    const Eigen::Vector3i ci = coords(i);
    for (std::size_t o = 0; o < offsets_.size(); ++o) {
      const std::int32_t j = nodeAt(ci + offsets_[o]);
      if (j >= 0 && std::isfinite(toGoal[std::size_t(j)]) && (ways_[std::size_t(i)] >> o & 1u))
        links_[std::size_t(i)] |= 1u << o;
    }
  }
}

// Nodes off the map (blocked, or cut off from the goal) lead to the nearest node on it.
void SimulatedOperator::leadOntoMap(const std::vector<double>& toGoal) {
  std::vector<double> toMap(std::size_t(nodeCount()), kInf);
  bool anyReachable = false;
  for (std::int32_t i = 0; i < nodeCount(); ++i)
    if (std::isfinite(toGoal[std::size_t(i)])) {
      toMap[std::size_t(i)] = 0;
      anyReachable = true;
    }
  if (anyReachable) {
    std::vector<std::int32_t> escape(std::size_t(nodeCount()), -1);
    relax(
        toMap, &escape, [&](std::int32_t j) { return !std::isfinite(toGoal[std::size_t(j)]); },
        [](std::int32_t) { return 1.0; }, true);
    for (std::int32_t i = 0; i < nodeCount(); ++i)
      if (!std::isfinite(toGoal[std::size_t(i)])) next_[std::size_t(i)] = escape[std::size_t(i)];
  }
  to_map_.assign(std::size_t(nodeCount()), 0.f);
  for (std::int32_t i = 0; i < nodeCount(); ++i) to_map_[std::size_t(i)] = float(toMap[std::size_t(i)]);
}

// The route from init, for pictures; found when init lies on the map.
void SimulatedOperator::traceRoute(const Scene& scene, const std::vector<double>& toGoal) {
  route_scene_ = {scene.init};
  const std::int32_t start = node(scene.init);
  route_found_ = start >= 0 && std::isfinite(toGoal[std::size_t(start)]);
  if (route_found_)
    for (std::int32_t k = start; k >= 0 && !at_goal_[std::size_t(k)]; k = next_[std::size_t(k)])
      route_scene_.push_back(rep_[std::size_t(next_[std::size_t(k)])]);
  route_scene_.push_back(scene.goal);
  if (!route_found_) {  // no way in the person's view: the felt force leads, or else the goal
    std::fill(next_.begin(), next_.end(), -1);
    std::fill(at_goal_.begin(), at_goal_.end(), 1);
  }
}

}  // namespace ariadne::haptic
