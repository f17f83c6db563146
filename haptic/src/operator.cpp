#include "ariadne/haptic/operator.h"

#include "ariadne/guidance/heading.h"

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
  if (relations && p.min_speed > p.max_speed)
    throw std::invalid_argument("operator: min_speed must not exceed max_speed");
  positive(p.lead, "lead");
  positive(p.look_ahead, "look_ahead");
  nonNegative(p.yield_detour, "yield_detour");
  nonNegative(p.wall_aversion, "wall_aversion");
  positive(p.yield_force, "yield_force");
  nonNegative(p.caution_s, "caution_s");
  if (!(p.caution_ratio > 0 && p.caution_ratio <= 1))
    throw std::invalid_argument("operator: caution_ratio must be in (0, 1]");
  nonNegative(p.reaction_s, "reaction_s");
  nonNegative(p.onset_s, "onset_s");
  nonNegative(p.mass, "mass");
  positive(p.stiffness, "stiffness");
  nonNegative(p.damping, "damping");
  nonNegative(p.noise_base, "noise_base");
  nonNegative(p.noise_per_speed, "noise_per_speed");
  positive(p.noise_tau, "noise_tau");
  nonNegative(p.turn_at_s, "turn_at_s");
  positive(p.turn_s, "turn_s");
  for (const auto& [v, name] :
       {std::pair{p.turn_roll_deg, "turn_roll_deg"}, std::pair{p.turn_pitch_deg, "turn_pitch_deg"},
        std::pair{p.turn_yaw_deg, "turn_yaw_deg"}})
    if (!(std::abs(v) <= 180))
      throw std::invalid_argument(std::string("operator: ") + name + " must be in [-180, 180]");
}

}  // namespace

void OperatorParams::validate() const { check(*this, true); }

Eigen::Quaterniond OperatorParams::turnAt(double t) const noexcept {
  if (!turns() || !(t > turn_at_s)) return Eigen::Quaterniond::Identity();
  const double s = std::min(1.0, (t - turn_at_s) / turn_s);
  const Eigen::Quaterniond whole(
      rpyRotation(Eigen::Vector3d(turn_roll_deg, turn_pitch_deg, turn_yaw_deg) * kRadPerDeg));
  return Eigen::Quaterniond::Identity().slerp(s, whole);
}

OperatorParams OperatorParams::load(const std::string& path, OperatorParams p) {
  const std::pair<const char*, double*> reals[] = {{"margin", &p.margin},
                                                   {"wall_aversion", &p.wall_aversion},
                                                   {"steering_tau", &p.steering_tau},
                                                   {"max_speed", &p.max_speed},
                                                   {"min_speed", &p.min_speed},
                                                   {"lead", &p.lead},
                                                   {"look_ahead", &p.look_ahead},
                                                   {"caution_s", &p.caution_s},
                                                   {"caution_ratio", &p.caution_ratio},
                                                   {"reaction_s", &p.reaction_s},
                                                   {"onset_s", &p.onset_s},
                                                   {"yield_detour", &p.yield_detour},
                                                   {"yield_force", &p.yield_force},
                                                   {"mass", &p.mass},
                                                   {"stiffness", &p.stiffness},
                                                   {"damping", &p.damping},
                                                   {"noise_base", &p.noise_base},
                                                   {"noise_per_speed", &p.noise_per_speed},
                                                   {"noise_tau", &p.noise_tau},
                                                   {"turn_at_s", &p.turn_at_s},
                                                   {"turn_s", &p.turn_s},
                                                   {"turn_roll_deg", &p.turn_roll_deg},
                                                   {"turn_pitch_deg", &p.turn_pitch_deg},
                                                   {"turn_yaw_deg", &p.turn_yaw_deg}};
  int speedLine = 0;  // the later of the min_speed and max_speed lines
  forEachYamlNumber(path, "operator", [&](const std::string& field, int line, const YamlNumber& value) {
    if (field == "min_speed" || field == "max_speed") speedLine = std::max(speedLine, line);
    bool known = false;
    for (const auto& [name, slot] : reals)
      if (field == name) {
        *slot = value.real();
        known = true;
      }
    if (field == "grid_2d" || field == "grid_3d") {
      // Beyond int's range int(n) is undefined (UBSan in tests/fuzz/fuzz_yaml); -1 fails validate().
      const long long n = value.integer();
      (field == "grid_2d" ? p.grid_2d : p.grid_3d) = n > -1000000 && n < 1000000 ? int(n) : -1;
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

SimulatedOperator::SimulatedOperator(const Scene& scene, const WorkspaceMapping& mapping, const OperatorParams& params)
    : p_(params),
      map_(mapping),
      dim_(scene.dim),
      lo_(scene.lo),
      goal_(scene.goal),
      period_(scene.topology() == Space::SE2 ? 2 * kPi * scene.heading_scale : 0.0) {
  p_.validate();
  walls_ = std::make_unique<CollisionChecker>(scene);
  CollisionChecker& checker = *walls_;
  const double radius = checker.robotRadius(dim_);
  const double h = layOutGrid(scene);
  // The person looks at least as closely as the planner's finest cells: a passage the planner
  // finds passable holds a free cell of that size, so a sample lattice that fine meets it.
  const double finest = scene.finestCell();
  const int per_axis = std::clamp(int(std::ceil(h / finest - 1e-9)), 1, dim_ == 2 ? 16 : 6);
  lookAtCells(scene, checker, per_axis, h);
  findWays(checker, std::min(finest, h) / 4);
  spreadClearances();
  measureWidths();
  const std::vector<double> toGoal = distancesToGoal(scene, checker, p_.margin * radius, h);
  linkMap(toGoal);
  leadOntoMap(toGoal);
  traceRoute(scene, toGoal);
  reset(0);
}

double SimulatedOperator::routeTime() const noexcept {
  double t = 0;
  for (std::size_t k = 0; k + 1 < route_scene_.size(); ++k) {
    const std::int32_t i = node(route_scene_[k]);
    const double width = i >= 0 ? width_[std::size_t(i)] : 0.0;
    const double speed = std::clamp(width / map_.scale / p_.steering_tau, p_.min_speed, p_.max_speed);
    t += guidance::sceneNorm(route_scene_[k + 1] - route_scene_[k], dim_) / map_.scale / speed;
  }
  return t;
}

std::int32_t SimulatedOperator::node(const Vec3& qAny) const noexcept {
  const Vec3 q = guidance::headingInto(qAny, lo_.z(), period_);  // SE2: the turn as the map holds it
  std::int32_t idx = 0, stride = 1;
  for (int a = 0; a < dim_; ++a) {
    const int c = std::clamp(int(std::floor((q[a] - lo_[a]) / cell_size_[a])), 0, n_[a] - 1);
    if (!std::isfinite(q[a])) return -1;
    idx += c * stride;
    stride *= n_[a];
  }
  return idx;
}

// The robot fits at device point p in the scene's exact geometry, as the person sees it.
bool SimulatedOperator::fits(const Vec3& device) noexcept {
  return device.allFinite() && !walls_->inCollision(map_.toScene(device));
}

// Whether the robot moves straight from device point a to b without meeting a wall, checked at
// a few points between (a person sees a corner in the way, not every sliver); true from a robot
// already in a wall (nothing to see past from there).
bool SimulatedOperator::clearWay(const Vec3& a, const Vec3& b) noexcept {
  constexpr int kLooks = 4;
  if (!fits(a)) return true;
  for (int i = 1; i <= kLooks; ++i)
    if (!fits(a + (b - a) * (double(i) / (kLooks + 1)))) return false;
  return true;
}

bool SimulatedOperator::onMap(const Vec3& device) const noexcept {
  const std::int32_t k = node(map_.toScene(device));
  return k >= 0 && std::isfinite(to_goal_[std::size_t(k)]);
}

// Whether the straight way between two device points stays on the map, sampled at half a node.
bool SimulatedOperator::inSight(const Vec3& from, const Vec3& to) const noexcept {
  const Vec3 a = map_.toScene(from), d = map_.toScene(to) - a;
  const double len = guidance::sceneNorm(d, dim_);
  const double step = 0.5 * (dim_ == 2 ? std::min(cell_size_.x(), cell_size_.y()) : cell_size_.minCoeff());
  const int n = std::min(128, int(std::ceil(len / step)));
  for (int i = 1; i <= n; ++i) {
    const std::int32_t k = node(a + d * (double(i) / n));
    if (k < 0 || !std::isfinite(to_goal_[std::size_t(k)])) return false;
  }
  return true;
}

Vec3 SimulatedOperator::nodePoint(std::int32_t i) const noexcept {
  Vec3 q = lo_;
  const int c[3] = {i % n_[0], i / n_[0] % n_[1], i / (n_[0] * n_[1])};
  for (int a = 0; a < dim_; ++a) q[a] = lo_[a] + (c[a] + 0.5) * cell_size_[a];
  return q;
}

Vec3 SimulatedOperator::ahead(const Vec3& q, double dist, const Vec3& felt, double* width) const noexcept {
  std::int32_t k = node(q);
  if (width) *width = k >= 0 ? width_[std::size_t(k)] : 0.0;
  // How much a detour along the felt force is worth, in scene metres per unit of alignment.
  const double fn = guidance::sceneNorm(felt, dim_);
  const double bias = fn > 0 ? p_.yield_detour *
                                   (dim_ == 2 ? std::min(cell_size_.x(), cell_size_.y()) : cell_size_.minCoeff()) *
                                   std::min(1.0, fn / p_.yield_force)
                             : 0;
  const Vec3 fdir = fn > 0 ? Vec3(felt / fn) : Vec3::Zero();
  if (!route_found_ && fn > 0.2 * p_.yield_force) return q + fdir * dist;  // no way of its own: the force leads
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
        const std::int32_t j = k + offset_index_[o];
        if (j == prev || !usable(o, j)) continue;
        const Vec3 d = rep_[std::size_t(j)] - rep_[std::size_t(k)];
        const double len = guidance::sceneNorm(d, dim_);
        const double cost = remaining[std::size_t(j)] + len - bias * std::max(0.0, fdir.dot(d) / len);
        if (cost < best) {
          best = cost;
          nxt = j;
        }
      }
    };
    if (!std::isfinite(to_goal_[std::size_t(k)]) && std::isfinite(to_map_[std::size_t(k)]) && bias > 0) {
      // Off the map (in an obstacle, say): back onto it, the way the felt force says if it says.
      choose([&](std::size_t, std::int32_t j) { return std::isfinite(to_map_[std::size_t(j)]); }, to_map_);
    } else if (links_[std::size_t(k)] && !at_goal_[std::size_t(k)]) {
      // On the map: along the links towards the goal.
      choose([&](std::size_t o, std::int32_t) { return (links_[std::size_t(k)] >> o & 1u) != 0; }, to_goal_);
    }
    const Vec3 to = (at_goal_[std::size_t(k)] || nxt < 0) ? goal_ : rep_[std::size_t(nxt)];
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
  since_start_ = 0;
  was_colliding_ = false;
  noise_.setZero();
  target_ = map_.toDevice(route_scene_.front());
  shown_ = seen_heading_ = std::numeric_limits<double>::quiet_NaN();
}

Vec3 SimulatedOperator::handForce(double dt, const Vec3& p, const Vec3& v, const Vec3& felt, bool colliding) noexcept {
  return handForce(dt, p, v, felt, colliding, p);
}

Vec3 SimulatedOperator::handForce(double dt, const Vec3& p, const Vec3& v, const Vec3& felt, bool colliding,
                                  const Vec3& seen) noexcept {
  if (!(dt > 0) || !std::isfinite(dt) || !p.allFinite() || !v.allFinite() || !seen.allFinite()) return Vec3::Zero();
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
  // Setting off: the speed rises smoothly from rest (a movement's onset, not a step).
  since_start_ += dt;
  if (since_start_ < p_.onset_s) {
    const double s = since_start_ / p_.onset_s;
    speed *= s * s * (3 - 2 * s);
  }
  const Vec3 toAim = aim - target_;
  const double gap = toAim.norm();
  if (gap > 0) {
    const Vec3 step = toAim * (std::min(gap, speed * dt) / gap);
    // Straight at the aim the target cuts the route's corners; where that would take it off the
    // map (into an obstacle: round a thin wall's end, say) it follows the route instead. From in
    // there the nearest ways out can lie on both sides of the wall, and it would flip between them
    // with the hand held against the wall for good.
    if (onMap(target_) && !onMap(target_ + step))
      target_ = map_.toDevice(ahead(map_.toScene(target_), step.norm() * map_.scale, feltOk, nullptr));
    else target_ += step;
  }
  // The leash holds the target near where the person sees the robot (held by a wall, that is
  // not where the hand has pushed the stylus), and in sight of it: across a thin wall the next
  // lane is near in a straight line, but a target there is a lane ahead, and the hand pulled at it
  // through the wall would stay against the wall. In sight means on the map and, in the scene's
  // exact geometry, with no wall's corner between: where guidance has carried the hand round a
  // corner ahead of the target, the hand pulled back at it would cut the corner into the wall.
  // Such a target starts again along the route from the robot; its velocity stays the running
  // one (a jump is where the person looks, not a push).
  Vec3 targetVel = (target_ - before) / dt;
  const Vec3 leash = target_ - seen;
  if (onMap(seen) && !inSight(seen, target_)) {  // (from a robot off the map nothing is in sight)
    target_ = map_.toDevice(ahead(map_.toScene(seen), std::min(leash.norm(), p_.lead) * map_.scale, feltOk, nullptr));
    const Vec3 held = target_ - seen;
    if (held.norm() > p_.lead) target_ = seen + held * (p_.lead / held.norm());
  } else if (leash.dot(map_.toDevice(ahead(map_.toScene(seen), p_.look_ahead * map_.scale, feltOk, nullptr)) - seen) <
                 0 &&
             !clearWay(seen, target_)) {
    target_ = seen;  // behind a corner the hand was carried round: on from where the robot is
  } else if (leash.norm() > p_.lead) {
    target_ = seen + leash * (p_.lead / leash.norm());
    // Drawn in across a wall's corner: along the route from the robot instead.
    if (!fits(target_) && fits(seen))
      target_ = map_.toDevice(ahead(map_.toScene(seen), p_.lead * map_.scale, feltOk, nullptr));
    targetVel = (target_ - before) / dt;
  }
  if (dim_ == 2) target_.z() = 0;
  if (dim_ == 3 && std::isfinite(shown_)) {  // the heading shown, as seen after the reaction time
    seen_heading_ = std::isfinite(seen_heading_)
                        ? seen_heading_ + std::min(1.0, dt / p_.reaction_s) * (shown_ - seen_heading_)
                        : p.z();
    target_.z() = seen_heading_;
    targetVel.z() = 0;
  }

  // Ornstein–Uhlenbeck motor noise, its size growing with the intended speed.
  const double sigma = p_.noise_base + p_.noise_per_speed * speed;
  const double a = std::min(1.0, dt / p_.noise_tau), b = sigma * std::sqrt(2 * dt / p_.noise_tau);
  for (int k = 0; k < dim_; ++k) noise_[k] += -a * noise_[k] + b * normal_(rng_);

  Vec3 f = p_.stiffness * (target_ - p) + p_.damping * (targetVel - v) + noise_;
  return f.allFinite() ? f : Vec3::Zero();
}

}  // namespace ariadne::haptic
