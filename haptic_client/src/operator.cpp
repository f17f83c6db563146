#include "ariadne/haptic/operator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>

#include "ariadne/common/collision.h"
#include "ariadne/common/error.h"
#include "ariadne/common/yaml_numbers.h"

namespace ariadne::haptic {

namespace {

// Each field in its own range; with `relations`, also the order between fields (min_speed ≤
// max_speed), which a file may only satisfy once all of it is read.
void check(const OperatorParams& p, bool relations) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(std::string("operator: ") + name + " must be > 0");
  };
  auto nonNegative = [](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v)) throw std::invalid_argument(std::string("operator: ") + name + " must be >= 0");
  };
  if (p.grid_2d < 4 || p.grid_2d > 2048) throw std::invalid_argument("operator: grid_2d must be in [4, 2048]");
  if (p.grid_3d < 4 || p.grid_3d > 256) throw std::invalid_argument("operator: grid_3d must be in [4, 256]");
  nonNegative(p.margin, "margin");
  positive(p.steering_tau, "steering_tau");
  positive(p.max_speed, "max_speed");
  positive(p.min_speed, "min_speed");
  if (relations && p.min_speed > p.max_speed) throw std::invalid_argument("operator: min_speed must not exceed max_speed");
  positive(p.lead, "lead");
  positive(p.look_ahead, "look_ahead");
  nonNegative(p.yield_detour, "yield_detour");
  nonNegative(p.wall_aversion, "wall_aversion");
  positive(p.yield_force, "yield_force");
  nonNegative(p.caution_s, "caution_s");
  if (!(p.caution_ratio > 0 && p.caution_ratio <= 1)) throw std::invalid_argument("operator: caution_ratio must be in (0, 1]");
  nonNegative(p.reaction_s, "reaction_s");
  nonNegative(p.mass, "mass");
  positive(p.stiffness, "stiffness");
  nonNegative(p.damping, "damping");
  nonNegative(p.noise_base, "noise_base");
  nonNegative(p.noise_per_speed, "noise_per_speed");
  positive(p.noise_tau, "noise_tau");
}

}  // namespace

void OperatorParams::validate() const { check(*this, true); }

OperatorParams OperatorParams::load(const std::string& path, OperatorParams p) {
  const std::pair<const char*, double*> reals[] = {
      {"margin", &p.margin}, {"wall_aversion", &p.wall_aversion}, {"steering_tau", &p.steering_tau},
      {"max_speed", &p.max_speed}, {"min_speed", &p.min_speed}, {"lead", &p.lead}, {"look_ahead", &p.look_ahead},
      {"caution_s", &p.caution_s}, {"caution_ratio", &p.caution_ratio}, {"reaction_s", &p.reaction_s},
      {"yield_detour", &p.yield_detour}, {"yield_force", &p.yield_force}, {"mass", &p.mass},
      {"stiffness", &p.stiffness}, {"damping", &p.damping}, {"noise_base", &p.noise_base},
      {"noise_per_speed", &p.noise_per_speed}, {"noise_tau", &p.noise_tau}};
  int speedLine = 0;  // the later of the min_speed and max_speed lines
  forEachYamlNumber(path, "operator", [&](const std::string& field, int line, double value) {
    if (field == "min_speed" || field == "max_speed") speedLine = std::max(speedLine, line);
    bool known = false;
    for (const auto& [name, slot] : reals)
      if (field == name) {
        *slot = value;
        known = true;
      }
    if (field == "grid_2d" || field == "grid_3d") {
      // Beyond int's range, or NaN, int(value) is undefined (UBSan in tests/fuzz/fuzz_yaml); -1 fails validate().
      (field == "grid_2d" ? p.grid_2d : p.grid_3d) = std::abs(value) < 1e6 ? int(value) : -1;
      known = true;
    }
    if (!known) throw InputError(path, line, "unknown operator parameter '" + field + "'");
    try {  // the fields read so far were in range: only this one can be out of it
      check(p, false);
    } catch (const std::invalid_argument& e) {
      throw InputError(path, line, e.what());
    }
  });
  try {
    check(p, true);
  } catch (const std::invalid_argument& e) {
    throw InputError(path, speedLine, e.what());
  }
  return p;
}

namespace {

using Heap = std::priority_queue<std::pair<double, std::int32_t>, std::vector<std::pair<double, std::int32_t>>,
                                 std::greater<>>;

}  // namespace

SimulatedOperator::SimulatedOperator(const Scene& scene, const WorkspaceMapping& mapping, const OperatorParams& params)
    : p_(params), map_(mapping), dim_(scene.dim), lo_(scene.lo), goal_(scene.goal) {
  p_.validate();
  CollisionChecker checker(scene);
  const Eigen::AlignedBox3d rb = checker.robotBox();
  double radius = std::numeric_limits<double>::infinity();
  for (int a = 0; a < dim_; ++a) radius = std::min(radius, rb.sizes()[a] / 2);
  const double margin = p_.margin * radius;
  auto clear = [&](const Vec3& q, double m) {
    if (!scene.inBounds(q)) return false;
    return m > 0 ? checker.proximity(q, m) == CollisionChecker::Proximity::Clear : !checker.inCollision(q);
  };

  // The grid of the person's view.
  double longest = 0;
  for (int a = 0; a < dim_; ++a) longest = std::max(longest, scene.hi[a] - scene.lo[a]);
  const double h = longest / (dim_ == 2 ? p_.grid_2d : p_.grid_3d);
  for (int a = 0; a < 3; ++a) {
    n_[a] = a < dim_ ? std::max(1, int(std::lround((scene.hi[a] - scene.lo[a]) / h))) : 1;
    cellSize_[a] = a < dim_ ? (scene.hi[a] - scene.lo[a]) / n_[a] : 1.0;
  }
  const std::int32_t count = n_[0] * n_[1] * n_[2];
  std::vector<char> free(std::size_t(count), 0);
  for (std::int32_t i = 0; i < count; ++i) free[std::size_t(i)] = clear(nodePoint(i), margin);
  auto coords = [&](std::int32_t i) { return Eigen::Vector3i(i % n_[0], i / n_[0] % n_[1], i / (n_[0] * n_[1])); };
  auto index = [&](const Eigen::Vector3i& c) -> std::int32_t {
    for (int a = 0; a < 3; ++a)
      if (c[a] < 0 || c[a] >= n_[a]) return -1;
    return c[0] + n_[0] * (c[1] + n_[1] * c[2]);
  };
  std::vector<Eigen::Vector3i>& offsets = offsets_;
  for (int dz = (dim_ == 3 ? -1 : 0); dz <= (dim_ == 3 ? 1 : 0); ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) {
          offsets.emplace_back(dx, dy, dz);
          offsetIndex_.push_back(dx + n_[0] * (dy + n_[1] * dz));
        }
  auto dijkstra = [&](std::vector<double>& dist, std::vector<std::int32_t>* parent, auto&& usable, auto&& edgeOk,
                      auto&& weight) {
    Heap open;
    for (std::int32_t i = 0; i < count; ++i)
      if (std::isfinite(dist[std::size_t(i)])) open.emplace(dist[std::size_t(i)], i);
    while (!open.empty()) {
      auto [d, i] = open.top();
      open.pop();
      if (d > dist[std::size_t(i)]) continue;
      const Eigen::Vector3i ci = coords(i);
      for (const auto& o : offsets) {
        const std::int32_t j = index(ci + o);
        if (j < 0 || !usable(j)) continue;
        const double nd = d + (nodePoint(j) - nodePoint(i)).norm() * weight(j);
        if (nd >= dist[std::size_t(j)] || !edgeOk(i, j)) continue;
        dist[std::size_t(j)] = nd;
        if (parent) (*parent)[std::size_t(j)] = i;
        open.emplace(nd, j);
      }
    }
  };
  const double inf = std::numeric_limits<double>::infinity();

  // Width: twice the distance from each free point to the nearest blocked point or the bounds.
  std::vector<double> toBlocked(std::size_t(count), inf);
  for (std::int32_t i = 0; i < count; ++i) {
    if (!free[std::size_t(i)]) {
      toBlocked[std::size_t(i)] = 0;
      continue;
    }
    const Vec3 q = nodePoint(i);
    for (int a = 0; a < dim_; ++a)
      toBlocked[std::size_t(i)] =
          std::min({toBlocked[std::size_t(i)], q[a] - scene.lo[a] + cellSize_[a] / 2, scene.hi[a] - q[a] + cellSize_[a] / 2});
  }
  auto unit = [](std::int32_t) { return 1.0; };
  dijkstra(toBlocked, nullptr, [&](std::int32_t j) { return free[std::size_t(j)] != 0; },
           [](std::int32_t, std::int32_t) { return true; }, unit);
  // The width of the way (what the steering law needs) is that of the corridor the point lies in,
  // not its distance to the nearest wall: the largest clearance within three grid steps.
  width_.assign(std::size_t(count), 0.f);
  const int r = 3;
  for (std::int32_t i = 0; i < count; ++i) {
    if (!free[std::size_t(i)]) continue;
    const Eigen::Vector3i ci = coords(i);
    double best = 0;
    for (int dz = (dim_ == 3 ? -r : 0); dz <= (dim_ == 3 ? r : 0); ++dz)
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const std::int32_t j = index(ci + Eigen::Vector3i(dx, dy, dz));
          if (j >= 0 && free[std::size_t(j)]) best = std::max(best, toBlocked[std::size_t(j)]);
        }
    width_[std::size_t(i)] = float(2 * (margin + std::max(0.0, best - h / 2)));
  }

  // Distance to the goal over free points whose connecting midpoints are clear too.
  next_.assign(std::size_t(count), -1);
  atGoal_.assign(std::size_t(count), 0);
  std::vector<double> toGoal(std::size_t(count), inf);
  const double mg = std::min(margin, 0.9 * checker.clearance(scene.goal));
  auto visible = [&](const Vec3& a, const Vec3& b, double m) {
    const int n = std::max(1, int(std::ceil((b - a).norm() / (h / 4))));
    for (int k = 0; k <= n; ++k)
      if (!clear(a + (b - a) * (double(k) / n), m)) return false;
    return true;
  };
  const std::int32_t goalNode = node(scene.goal);
  if (goalNode >= 0) {
    const Eigen::Vector3i cg = coords(goalNode);
    for (int dz = (dim_ == 3 ? -3 : 0); dz <= (dim_ == 3 ? 3 : 0); ++dz)
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) {
          const std::int32_t j = index(cg + Eigen::Vector3i(dx, dy, dz));
          if (j >= 0 && free[std::size_t(j)] && visible(nodePoint(j), scene.goal, mg)) {
            toGoal[std::size_t(j)] = (nodePoint(j) - scene.goal).norm();
            atGoal_[std::size_t(j)] = 1;
          }
        }
  }
  // People keep off walls where they can: a way close to one counts as longer.
  auto aversion = [&](std::int32_t j) { return 1.0 + p_.wall_aversion * h / std::max(toBlocked[std::size_t(j)], h / 2); };
  dijkstra(toGoal, &next_, [&](std::int32_t j) { return free[std::size_t(j)] != 0; },
           [&](std::int32_t i, std::int32_t j) { return clear((nodePoint(i) + nodePoint(j)) / 2, margin); }, aversion);
  // Links between points on the map, for the choice of way at each step.
  links_.assign(std::size_t(count), 0);
  toGoal_.assign(std::size_t(count), std::numeric_limits<float>::infinity());
  for (std::int32_t i = 0; i < count; ++i) {
    if (!std::isfinite(toGoal[std::size_t(i)])) continue;
    toGoal_[std::size_t(i)] = float(toGoal[std::size_t(i)]);
    const Eigen::Vector3i ci = coords(i);
    for (std::size_t o = 0; o < offsets.size(); ++o) {
      const std::int32_t j = index(ci + offsets[o]);
      if (j >= 0 && std::isfinite(toGoal[std::size_t(j)]) && clear((nodePoint(i) + nodePoint(j)) / 2, margin))
        links_[std::size_t(i)] |= 1u << o;
    }
  }
  // Points off the map (blocked, or cut off from the goal) lead to the nearest point on it.
  std::vector<double> toMap(std::size_t(count), inf);
  bool anyReachable = false;
  for (std::int32_t i = 0; i < count; ++i)
    if (std::isfinite(toGoal[std::size_t(i)])) {
      toMap[std::size_t(i)] = 0;
      anyReachable = true;
    }
  if (anyReachable) {
    std::vector<std::int32_t> escape(std::size_t(count), -1);
    dijkstra(toMap, &escape, [&](std::int32_t j) { return !std::isfinite(toGoal[std::size_t(j)]); },
             [](std::int32_t, std::int32_t) { return true; }, unit);
    for (std::int32_t i = 0; i < count; ++i)
      if (!std::isfinite(toGoal[std::size_t(i)])) next_[std::size_t(i)] = escape[std::size_t(i)];
  }
  toMap_.assign(std::size_t(count), 0.f);
  for (std::int32_t i = 0; i < count; ++i) toMap_[std::size_t(i)] = float(toMap[std::size_t(i)]);

  // The route from init, for pictures; found when init lies on the map.
  route_scene_ = {scene.init};
  const std::int32_t start = node(scene.init);
  route_found_ = start >= 0 && std::isfinite(toGoal[std::size_t(start)]);
  if (route_found_)
    for (std::int32_t k = start; k >= 0 && !atGoal_[std::size_t(k)]; k = next_[std::size_t(k)])
      route_scene_.push_back(nodePoint(next_[std::size_t(k)]));
  route_scene_.push_back(scene.goal);
  if (!route_found_) {  // no map: aim straight at the goal
    std::fill(next_.begin(), next_.end(), -1);
    std::fill(atGoal_.begin(), atGoal_.end(), 1);
  }
  reset(0);
}

std::int32_t SimulatedOperator::node(const Vec3& q) const noexcept {
  std::int32_t idx = 0, stride = 1;
  for (int a = 0; a < dim_; ++a) {
    const int c = std::clamp(int(std::floor((q[a] - lo_[a]) / cellSize_[a])), 0, n_[a] - 1);
    if (!std::isfinite(q[a])) return -1;
    idx += c * stride;
    stride *= n_[a];
  }
  return idx;
}

Vec3 SimulatedOperator::nodePoint(std::int32_t i) const noexcept {
  Vec3 q = lo_;
  const int c[3] = {i % n_[0], i / n_[0] % n_[1], i / (n_[0] * n_[1])};
  for (int a = 0; a < dim_; ++a) q[a] = lo_[a] + (c[a] + 0.5) * cellSize_[a];
  return q;
}

Vec3 SimulatedOperator::ahead(const Vec3& q, double dist, const Vec3& felt, double* width) const noexcept {
  std::int32_t k = node(q);
  if (width) *width = k >= 0 ? width_[std::size_t(k)] : 0.0;
  // How much a detour along the felt force is worth, in scene metres per unit of alignment.
  const double fn = guidance::sceneNorm(felt, dim_);
  const double bias = fn > 0 ? p_.yield_detour * (dim_ == 2 ? std::min(cellSize_.x(), cellSize_.y()) : cellSize_.minCoeff()) * std::min(1.0, fn / p_.yield_force) : 0;
  const Vec3 fdir = fn > 0 ? Vec3(felt / fn) : Vec3::Zero();
  Vec3 cur = q;
  std::int32_t prev = -1;
  for (int step = 0; step < 64 && k >= 0; ++step) {
    std::int32_t nxt = next_[std::size_t(k)];
    // The neighbour j that minimises remaining(j) + step length minus the felt force's say.
    auto choose = [&](auto&& usable, const std::vector<float>& remaining) {
      const Eigen::Vector3i ck(k % n_[0], k / n_[0] % n_[1], k / (n_[0] * n_[1]));
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t o = 0; o < offsets_.size(); ++o) {
        const Eigen::Vector3i cj = ck + offsets_[o];
        if (cj[0] < 0 || cj[1] < 0 || cj[2] < 0 || cj[0] >= n_[0] || cj[1] >= n_[1] || cj[2] >= n_[2]) continue;
        const std::int32_t j = k + offsetIndex_[o];
        if (j == prev || !usable(o, j)) continue;
        const Vec3 d = nodePoint(j) - nodePoint(k);
        const double len = guidance::sceneNorm(d, dim_);
        const double cost = remaining[std::size_t(j)] + len - bias * std::max(0.0, fdir.dot(d) / len);
        if (cost < best) {
          best = cost;
          nxt = j;
        }
      }
    };
    if (!std::isfinite(toGoal_[std::size_t(k)]) && std::isfinite(toMap_[std::size_t(k)]) && bias > 0) {
      // Off the map (in an obstacle, say): back onto it, the way the felt force says if it says.
      choose([&](std::size_t, std::int32_t j) { return std::isfinite(toMap_[std::size_t(j)]); }, toMap_);
    } else if (links_[std::size_t(k)] && !atGoal_[std::size_t(k)]) {
      // On the map: along the links towards the goal.
      choose([&](std::size_t o, std::int32_t) { return (links_[std::size_t(k)] >> o & 1u) != 0; }, toGoal_);
    }
    const Vec3 to = (atGoal_[std::size_t(k)] || nxt < 0) ? goal_ : nodePoint(nxt);
    const double d = guidance::sceneNorm(to - cur, dim_);
    if (d >= dist || to == goal_) return d > dist ? Vec3(cur + (to - cur) * (dist / d)) : to;
    cur = to;
    dist -= d;
    prev = k;
    k = nxt;
  }
  return cur;
}

void SimulatedOperator::reset(std::uint64_t seed) noexcept {
  rng_.seed(seed);
  normal_.reset();
  since_collision_ = 1e9;
  caution_left_ = 0;
  was_colliding_ = false;
  noise_.setZero();
  target_ = map_.toDevice(route_scene_.front());
}

Vec3 SimulatedOperator::handForce(double dt, const Vec3& p, const Vec3& v, const Vec3& felt, bool colliding) noexcept {
  if (!(dt > 0) || !std::isfinite(dt) || !p.allFinite() || !v.allFinite()) return Vec3::Zero();
  const Vec3 feltOk = felt.allFinite() ? felt : Vec3::Zero();
  // What the person sees: a collision starts caution once the reaction time has passed.
  if (colliding && !was_colliding_) since_collision_ = 0;
  was_colliding_ = colliding;
  since_collision_ += dt;
  if (colliding && since_collision_ >= p_.reaction_s) caution_left_ = p_.caution_s;
  caution_left_ = std::max(0.0, caution_left_ - dt);

  // The target runs along the person's route at the steering-law speed, on a leash to the hand.
  const Vec3 before = target_;
  double width = 0;
  const Vec3 aim = map_.toDevice(ahead(map_.toScene(target_), p_.look_ahead * map_.scale, feltOk, &width));
  double speed = std::clamp(width / map_.scale / p_.steering_tau, p_.min_speed, p_.max_speed);
  if (caution_left_ > 0) speed *= p_.caution_ratio;
  const Vec3 toAim = aim - target_;
  const double gap = toAim.norm();
  if (gap > 0) target_ += toAim * (std::min(gap, speed * dt) / gap);
  const Vec3 leash = target_ - p;
  if (leash.norm() > p_.lead) target_ = p + leash * (p_.lead / leash.norm());
  if (dim_ == 2) target_.z() = 0;
  const Vec3 targetVel = (target_ - before) / dt;

  // Ornstein–Uhlenbeck motor noise, its size growing with the intended speed.
  const double sigma = p_.noise_base + p_.noise_per_speed * speed;
  const double a = std::min(1.0, dt / p_.noise_tau), b = sigma * std::sqrt(2 * dt / p_.noise_tau);
  for (int k = 0; k < dim_; ++k) noise_[k] += -a * noise_[k] + b * normal_(rng_);

  Vec3 f = p_.stiffness * (target_ - p) + p_.damping * (targetVel - v) + noise_;
  return f.allFinite() ? f : Vec3::Zero();
}

}  // namespace ariadne::haptic
