#include "ariadne/planner/planner.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <cmath>
#include <queue>
#include <stdexcept>
#include <sstream>

#include "elapsed.h"

namespace ariadne::planner {
namespace {

// A step into an undecided cell costs this much more than its length: a way through decided
// cells up to this much longer is taken before a refinement. The shortest way otherwise grazes
// every obstacle's edge through the undecided cells there (on hole3d: 37 rounds and 20 k cells at
// max-depth 8, against none and 9,787 cells through the hole's certified middle). 2 made some
// channels of generated plates 1.13 times the full build's.
constexpr double kUndecidedCost = 1.5;
// Refinements on request may take the tree to this many times the cells a plan settled on.
constexpr std::size_t kRequestGrowth = 4;

std::string str(const Eigen::Vector3d& q, int dim) {
  std::ostringstream o;
  o << "(";
  for (int a = 0; a < dim; ++a) o << (a ? ", " : "") << q[a];
  o << ")";
  return o.str();
}

HarmonicOptions optionsFor(const Scene& scene) {
  HarmonicOptions o;
  o.method = parseHarmonicMethod(scene.planner.hf_method);
  return o;
}

}  // namespace

KauthamPlanner::KauthamPlanner(const Scene& scene, unsigned threads)
    : checker_(scene),
      dec_(scene),
      hf_(optionsFor(scene)),
      init_(wrapped(scene, scene.init)),
      goal_(wrapped(scene, scene.goal)),
      orientation_(scene.topology() == Space::SE3 ? scene.init_rpy : Eigen::Vector3d::Zero()) {
  if (threads == 0) threads = std::clamp(std::thread::hardware_concurrency(), 1u, 8u);
  checkers_.push_back(&checker_);
  for (unsigned t = 1; t < threads; ++t) {
    workers_.push_back(std::make_unique<CollisionChecker>(scene));
    checkers_.push_back(workers_.back().get());
  }
}

bool KauthamPlanner::checkQuery(const Eigen::Vector3d& q, const char* what) {
  if (!scene().inBounds(q)) {
    status_ = PlanStatus::InvalidQuery;
    message_ = std::string(what) + " " + str(q, scene().dim) + " lies outside the bounds";
    return false;
  }
  if (checker_.inCollision(q)) {
    status_ = PlanStatus::InvalidQuery;
    message_ = std::string(what) + " " + str(q, scene().dim) + " is in collision";
    return false;
  }
  return true;
}

std::vector<std::uint8_t> KauthamPlanner::passableSet(bool undecided_passable) const {
  const double delta = scene().planner.delta_obstacle;
  std::vector<std::uint8_t> p(dec_.leafCount());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto leaf = static_cast<std::int32_t>(i);
    // A capped cell is undecided: passable while the rounds look for the channel, not after.
    p[i] = dec_.leafNode(leaf).capped ? undecided_passable : dec_.transparency(leaf) >= delta;
  }
  // The cells holding init and goal hold a configuration known to be free.
  if (init_cell_ >= 0) p[init_cell_] = 1;
  if (goal_cell_ >= 0) p[goal_cell_] = 1;
  return p;
}

PlanStatus KauthamPlanner::solve(const Termination& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  built_ = false;
  if (!checkQuery(init_, "init") || !checkQuery(goal_, "goal")) return status_;
  const PlannerParams& pp = scene().planner;
  const int coarse = pp.coarse_depth >= 0 ? pp.coarse_depth : std::min(pp.max_depth, std::max(pp.min_depth, 5));
  status_ = dec_.build(checkers_, stop, refinesAlongChannel(scene()) ? coarse : -1);
  if (status_ != PlanStatus::Solved) {
    message_ = status_ == PlanStatus::TooManyCells
                   ? "the cell tree would exceed max-cells = " + std::to_string(scene().planner.max_cells) +
                         "; lower max-depth or raise max-cells"
                   : "the termination condition fired during decomposition";
    return status_;
  }
  built_ = true;
  return settle(stop, true, msSince(t0));
}

PlanStatus KauthamPlanner::settle(const Termination& stop, bool refactor, double decompose_ms) {
  if (!refinesAlongChannel(scene())) return finish(stop, refactor, decompose_ms);
  double build_ms = decompose_ms, route_ms = 0;
  int rounds = 0;
  if (const PlanStatus r = refineRounds(init_, stop, rounds, build_ms, route_ms); r != PlanStatus::Solved)
    return cutShort(r);
  PlanStatus s = finish(stop, refactor, 0.0);  // the model: undecided cells are not passable
  // In 3-D, on a new tree, once more for the channel's undecided neighbours, which the harmonic
  // function sees as walls beside it: split and solved again, the channel keeps within 1.1 times
  // the full build's on generated plates where it ran up to 1.103 times without
  // (test_refine.cpp). In 2-D the channels keep within it without, and it would split most of a
  // serpentine's walls (25 k cells and 49 ms against 18 k and 24 ms). Not on a goal move, which
  // would then refactor every time (hole3d: 4 ms a move against 0.9).
  double hf_ms = stats_.hf_ms;
  if (s == PlanStatus::Solved && scene().dim >= 3 && refactor) {
    std::vector<std::int32_t> split;
    cappedAround(channel_, split);  // the channel's own cells are decided
    const auto t1 = std::chrono::steady_clock::now();
    const PlanStatus r = split.empty() ? PlanStatus::NoChannel : dec_.refine(checkers_, split, stop, 1);
    build_ms += msSince(t1);
    // Cut short, the tree is as it was and so is the model: it stands.
    if (r == PlanStatus::Solved) {
      ++tree_;
      ++rounds;
      if (const PlanStatus q = refineRounds(init_, stop, rounds, build_ms, route_ms); q != PlanStatus::Solved)
        return cutShort(q);
      s = finish(stop, false, 0.0);
      hf_ms += stats_.hf_ms;
    }
  }
  stats_.hf_ms = hf_ms;
  stats_.refine_rounds = rounds;
  settled_cells_ = dec_.leafCount();
  stats_.decompose_ms = build_ms;
  stats_.channel_ms += route_ms;
  stats_.plan_ms = build_ms + stats_.hf_ms + stats_.channel_ms;
  return s;
}

PlanStatus KauthamPlanner::refineAt(const Eigen::Vector3d& q, bool& changed, const Termination& stop) {
  changed = false;
  if (!refinesAlongChannel(scene()) || !built_ || status_ != PlanStatus::Solved) return status_;
  if (!scene().inBounds(q) || checker_.inCollision(q)) return status_;  // nowhere to lead from
  // Requests may not grow the tree without bound: past kRequestGrowth times the cells the last
  // plan settled on, a user is led from the cells there are (a goal or obstacle move settles
  // anew).
  if (dec_.leafCount() >= kRequestGrowth * settled_cells_) return status_;
  const auto t0 = std::chrono::steady_clock::now();
  // The cells the model has now keep their potential (nodes keep their index when the tree is
  // refined in place); the way from q need only reach one of them that leads on.
  const std::size_t held = dec_.nodeCount();
  std::vector<double> heldPotential(held, INFINITY);
  for (std::size_t l = 0; l < dec_.leafCount(); ++l)
    heldPotential[std::size_t(dec_.leafNodeIndex(std::int32_t(l)))] = potential_[l];
  double build_ms = 0, route_ms = 0;
  int rounds = 0;
  // Cut short (the budget, max-cells), what was refined stays: the tree is whole, and the new
  // cells are solved below like any others.
  refineRounds(q, stop, rounds, build_ms, route_ms, &heldPotential);
  if (rounds == 0) return status_;  // nothing undecided on the way: the model stands
  changed = true;
  // The harmonic function on the new cells (and any passable cell that had no way on), with
  // every other cell's potential held: no stall where it was none, at a fraction of a whole
  // solve. The next refactorisation (a goal or obstacle move) solves it whole again.
  const auto t1 = std::chrono::steady_clock::now();
  const std::size_t L = dec_.leafCount();
  std::vector<std::uint8_t> unknown(L, 0);
  std::vector<double> potential(L, INFINITY);
  for (std::size_t l = 0; l < L; ++l) {
    const auto n = std::size_t(dec_.leafNodeIndex(std::int32_t(l)));
    if (n < held && std::isfinite(heldPotential[n])) potential[l] = heldPotential[n];
    else unknown[l] = passable_[l];
  }
  std::size_t solved = 0, stalled = 1;
  try {
    solved = HarmonicFunction::solveHeld(dec_, passable_, unknown, potential);
    stalled = HarmonicFunction::stalledCells(dec_, passable_, potential, goal_cell_);
  } catch (const std::exception&) {  // a system it cannot factor: solved whole below
  }
  // Held values that no longer fit: solved whole, whatever the budget, as the tree has grown.
  if (stalled > 0) return finish(Termination::never(), false, msSince(t0));
  potential_ = std::move(potential);
  stats_.stalled_cells = 0;
  stats_.hf_unknowns = solved;
  stats_.refine_rounds = rounds;
  return describe(build_ms + route_ms, msSince(t1));
}

PlanStatus KauthamPlanner::refineRounds(const Eigen::Vector3d& source, const Termination& stop, int& rounds,
                                        double& build_ms, double& route_ms, const std::vector<double>* held) {
  // The rounds look for the cheapest route with capped cells passable, not for the harmonic
  // function's channel: a route costs one graph search, where the harmonic function costs a
  // factorisation per round. Each round takes at least one capped cell deeper, and a capped cell
  // lies above max-depth, so the rounds end; the optimistic graph only loses connections as cells
  // split, so no route here means none in the full build either. Cut short, the tree is the last
  // whole one (a round that fails leaves it as it was) and passable_ is the model's again.
  std::vector<std::int32_t> split;
  PlanStatus r = PlanStatus::Solved;
  while (r == PlanStatus::Solved) {
    if (stop()) {
      r = PlanStatus::Timeout;
      break;
    }
    const auto t = std::chrono::steady_clock::now();
    init_cell_ = dec_.locate(init_);
    goal_cell_ = dec_.locate(goal_);
    passable_ = passableSet(true);
    const bool found = optimisticRoute(dec_.locate(source), split, held);
    route_ms += msSince(t);
    if (!found || split.empty()) break;  // no route: the model's solve says so
    const auto t1 = std::chrono::steady_clock::now();
    r = dec_.refine(checkers_, split, stop, scene().planner.refine_levels);
    build_ms += msSince(t1);
    if (r == PlanStatus::Solved) {
      ++rounds;
      ++tree_;  // leaf ids changed: the factor is stale
    }
  }
  init_cell_ = dec_.locate(init_);
  goal_cell_ = dec_.locate(goal_);
  passable_ = passableSet();
  return r;
}

PlanStatus KauthamPlanner::cutShort(PlanStatus r) {
  // The tree is whole but the model no longer fits it: nothing of it may be read, and the next
  // query plans afresh.
  built_ = false;
  status_ = r;
  potential_.clear();
  cls_.clear();
  channel_.clear();
  message_ = r == PlanStatus::TooManyCells ? "the cell tree would exceed max-cells while refining the channel"
                                           : "the termination condition fired while refining the channel";
  return status_;
}

bool KauthamPlanner::optimisticRoute(std::int32_t start, std::vector<std::int32_t>& split,
                                     const std::vector<double>* held) const {
  split.clear();
  const std::size_t L = dec_.leafCount();
  if (start < 0 || goal_cell_ < 0 || !passable_[start] || !passable_[goal_cell_]) return false;
  // To the goal: A* from the goal towards the start, whose straight-line distance is a consistent
  // estimate (no step costs less than its length), so the first time the start leaves the queue
  // its route is cheapest. With held potentials: Dijkstra from the start until the first decided
  // cell that has a way on.
  const auto anchored = [&](std::int32_t c) {
    if (dec_.leafNode(c).capped) return false;
    const auto n = std::size_t(dec_.leafNodeIndex(c));
    return n < held->size() && std::isfinite((*held)[n]);
  };
  std::vector<double> dist(L, INFINITY);
  std::vector<std::int32_t> from(L, Decomposition::kNone);
  using Entry = std::pair<double, std::int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const std::int32_t source = held ? start : goal_cell_;
  const Eigen::Vector3d target = dec_.centre(start);
  const auto estimate = [&](const Eigen::Vector3d& p) { return held ? 0.0 : dec_.distance(p, target); };
  dist[source] = 0;
  open.emplace(estimate(dec_.centre(source)), source);
  std::int32_t end = Decomposition::kNone;
  while (!open.empty()) {
    const auto [f, c] = open.top();
    open.pop();
    const Eigen::Vector3d pc = dec_.centre(c);
    if (f > dist[c] + estimate(pc) + 1e-12) continue;  // a stale entry
    if (held ? anchored(c) : c == start) {
      end = c;
      break;
    }
    for (const std::int32_t n : dec_.neighbours(c)) {
      if (!passable_[n]) continue;
      const Eigen::Vector3d pn = dec_.centre(n);
      const double dn = dist[c] + dec_.distance(pn, pc) * (dec_.leafNode(n).capped ? kUndecidedCost : 1.0);
      if (dn < dist[n]) {
        dist[n] = dn;
        from[n] = c;
        open.emplace(dn + estimate(pn), n);
      }
    }
  }
  if (end == Decomposition::kNone) return false;
  std::vector<std::int32_t> route;
  for (std::int32_t c = end; c != Decomposition::kNone; c = from[c])
    if (dec_.leafNode(c).capped) route.push_back(c);
  cappedAround(route, split);
  return true;
}

void KauthamPlanner::cappedAround(std::span<const std::int32_t> cells, std::vector<std::int32_t>& out) const {
  out.clear();
  std::vector<std::uint8_t> marked(dec_.leafCount(), 0);
  const auto add = [&](std::int32_t c) {
    if (dec_.leafNode(c).capped && !marked[c]) {
      marked[c] = 1;
      out.push_back(c);
    }
  };
  for (const std::int32_t c : cells) {
    add(c);
    for (const std::int32_t n : dec_.neighbours(c)) add(n);
  }
}

PlanStatus KauthamPlanner::finish(const Termination& stop, bool refactor, double decompose_ms) {
  const auto t1 = std::chrono::steady_clock::now();
  init_cell_ = dec_.locate(init_);
  goal_cell_ = dec_.locate(goal_);
  if (refactor) ++tree_;
  passable_ = passableSet();
  if (factored_tree_ != tree_ || passable_ != factored_) {
    factored_ = passable_;
    factored_tree_ = tree_;
    hf_.setup(dec_, factored_);
  }
  if (stop()) {
    status_ = PlanStatus::Timeout;
    message_ = "the termination condition fired before the harmonic function";
    return status_;
  }
  hf_.solve(goal_cell_, potential_);
  stats_.stalled_cells = hf_.stats().stalled_cells;
  stats_.hf_iterations = hf_.stats().iterations;
  stats_.hf_unknowns = hf_.stats().unknowns;
  return describe(decompose_ms, msSince(t1));
}

PlanStatus KauthamPlanner::describe(double decompose_ms, double hf_ms) {
  const auto t2 = std::chrono::steady_clock::now();
  const std::size_t L = dec_.leafCount();
  cls_.assign(L, CellClass::Free);
  stats_.cells = L;
  stats_.cells_free = stats_.cells_mixed = stats_.cells_obstacle = 0;
  for (std::size_t i = 0; i < L; ++i) {
    const double t = dec_.transparency(static_cast<std::int32_t>(i));
    if (!passable_[i]) cls_[i] = CellClass::Obstacle;
    (t >= 1.0 ? stats_.cells_free : t <= 0.0 ? stats_.cells_obstacle : stats_.cells_mixed)++;
  }
  channel_ = localChannel(init_cell_);
  const double accept = scene().planner.delta_acceptance;
  for (std::int32_t c : channel_)
    if (dec_.transparency(c) >= accept || c == init_cell_ || c == goal_cell_) cls_[c] = CellClass::Channel;
  const auto& ds = dec_.stats();
  stats_.samples = ds.collision_queries;
  stats_.collision_checks = ds.collision_queries + ds.distance_queries;
  stats_.cells_reused = ds.cells_reused;
  stats_.decompose_ms = decompose_ms;
  stats_.hf_ms = hf_ms;
  stats_.channel_ms = msSince(t2);
  stats_.plan_ms = decompose_ms + hf_ms + stats_.channel_ms;
  stats_.memory_bytes = dec_.memoryBytes();
  stats_.cells_capped = 0;
  for (std::size_t i = 0; i < L; ++i) stats_.cells_capped += dec_.leafNode(static_cast<std::int32_t>(i)).capped;
  if (channel_.empty()) {
    status_ = PlanStatus::NoChannel;
    message_ = "init " + str(init_, scene().dim) + " and goal " + str(goal_, scene().dim) +
               " are not connected through free cells at max-depth " + std::to_string(dec_.maxDepth());
  } else {
    status_ = PlanStatus::Solved;
    message_.clear();
  }
  return status_;
}

Cell KauthamPlanner::cell(std::int32_t leaf) const {
  Cell c = dec_.cell(leaf);
  c.potential = potential_.empty() ? INFINITY : potential_[leaf];
  c.cls = cls_.empty() ? c.cls : cls_[leaf];
  return c;
}

std::int32_t KauthamPlanner::nextCell(std::int32_t leaf) const noexcept {
  if (leaf < 0 || leaf == goal_cell_ || potential_.empty()) return Decomposition::kNone;
  return lowestNeighbour(
      leaf, dec_.neighbours(leaf), [&](std::int32_t i) { return potential_[i]; },
      [&](std::int32_t i) { return cls_[i]; }, [&](std::int32_t i) { return passable_[i] != 0; });
}

std::vector<std::int32_t> KauthamPlanner::localChannel(std::int32_t from) const {
  std::vector<std::int32_t> out;
  if (from < 0 || goal_cell_ < 0 || !passable_[from] || !std::isfinite(potential_[from])) return out;
  out.push_back(from);
  // Potentials strictly decrease along the way, so it ends within leafCount() steps.
  while (out.back() != goal_cell_ && out.size() <= dec_.leafCount()) {
    const std::int32_t next = nextCell(out.back());
    if (next == Decomposition::kNone) return {};
    out.push_back(next);
  }
  return out;
}

}  // namespace ariadne::planner
