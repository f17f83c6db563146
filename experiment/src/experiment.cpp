#include "ariadne/experiment/experiment.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "ariadne/haptic/contact.h"
#include "ariadne/haptic/hand.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/haptic/turning.h"
#include "ariadne/guidance/heading.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/report.h"
#include "ariadne/planner/roadmap.h"

namespace ariadne::experiment {

const char* toString(Method m) noexcept {
  switch (m) {
    case Method::None: return "none";
    case Method::Path: return "path";
    case Method::Balls: return "balls";
    case Method::Channels: return "channels";
  }
  return "?";
}

const char* paperName(Method m) noexcept {
  switch (m) {
    case Method::None: return "Without Guidance";
    case Method::Path: return "Solution Path";
    case Method::Balls: return "Attracting-Balls";
    case Method::Channels: return "Local Channels & Local Paths";
  }
  return "?";
}

std::vector<Method> parseMethods(const std::string& w) {
  if (w == "all") return {Method::None, Method::Path, Method::Balls, Method::Channels};
  for (Method m : {Method::None, Method::Path, Method::Balls, Method::Channels})
    if (w == toString(m)) return {m};
  throw std::invalid_argument("unknown method '" + w + "' (expected none, path, balls, channels or all)");
}

namespace {

constexpr std::size_t kMaxMarks = 4096;  // collision marks kept per trial (the count is exact)

Stat stat(const std::vector<double>& v) {
  Stat s;
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= double(v.size());
  if (v.size() > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / double(v.size() - 1));
  }
  return s;
}

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace

std::vector<Vec3> exitDirections(int dim) {
  std::vector<Vec3> d;
  if (dim == 2) {
    for (int k = 0; k < 16; ++k) d.emplace_back(std::cos(k * M_PI / 8), std::sin(k * M_PI / 8), 0);
  } else {  // the 98 directions of a 5x5x5 cube's surface lattice, normalised
    for (int x = -2; x <= 2; ++x)
      for (int y = -2; y <= 2; ++y)
        for (int z = -2; z <= 2; ++z)
          if (std::max({std::abs(x), std::abs(y), std::abs(z)}) == 2) d.push_back(Vec3(x, y, z).normalized());
  }
  return d;
}

MethodSummary summarize(Method m, const std::vector<TrialResult>& trials) {
  MethodSummary s;
  s.method = m;
  s.trials = int(trials.size());
  std::vector<double> col, time, samples, length;
  int done = 0;
  for (const auto& t : trials) {
    col.push_back(t.collisions);
    if (t.completed) {
      ++done;
      time.push_back(t.time_s);
      samples.push_back(t.samples);
      length.push_back(t.path_length_m);
    }
    s.max_penetration_m = std::max(s.max_penetration_m, t.max_penetration_m);
    s.peak_force_n = std::max(s.peak_force_n, t.peak_force_n);
  }
  s.success_rate = trials.empty() ? 0 : double(done) / double(trials.size());
  s.collisions = stat(col);
  s.time_s = stat(time);
  s.samples = stat(samples);
  s.path_length_m = stat(length);
  return s;
}

double exitDepth(CollisionChecker& checker, const Vec3& q, const std::vector<Vec3>& dirs, double step,
                 double tolerance) {
  if (!checker.inCollision(q)) return 0;
  const Scene& s = checker.scene();
  const double limit = (s.hi - s.lo).norm();
  double best = limit;
  for (const Vec3& d : dirs) {
    // March until free (or beyond the best so far), then bisect the last step.
    // The last probe is at the best so far itself: a step past it could skip an exit just short of it.
    double inside = 0, outside = -1;
    for (double t = step;; t += step) {
      const double at = std::min(t, best);
      if (!checker.inCollision(q + at * d)) {
        outside = at;
        break;
      }
      inside = at;
      if (at >= best) break;
    }
    if (outside < 0) continue;
    while (outside - inside > tolerance) {
      const double mid = (inside + outside) / 2;
      (checker.inCollision(q + mid * d) ? inside : outside) = mid;
    }
    best = std::min(best, outside);
  }
  return best;
}

Experiment::Experiment(const Scene& scene, const ExperimentConfig& cfg, const std::vector<Method>& methods)
    : scene_(scene), guided_(scene), cfg_(cfg) {
  // SE3: the slice of init's orientation. SE2: the heading guided as an arc (guidance/heading.h).
  if (scene.topology() != Space::SE2) requireTranslation(scene, "ariadne-experiment", true);
  if (!(cfg.time_limit_s >= 0) || !std::isfinite(cfg.time_limit_s))
    throw std::invalid_argument("time limit must be >= 0 s (0: automatic)");
  if (!(cfg.log_rate_hz > 0)) throw std::invalid_argument("log rate must be > 0 Hz");
  if (cfg.period_ns <= 0) throw std::invalid_argument("loop period must be > 0");
  if (!(cfg.goal_tolerance >= 0)) throw std::invalid_argument("goal tolerance must be >= 0");
  if (!(cfg.wall_reach >= 0) || !std::isfinite(cfg.wall_reach))
    throw std::invalid_argument("wall reach must be >= 0 robot radii");
  cfg_.op.validate();
  turning_ = scene.topology() == Space::SE2;
  mapping_ = turning_ ? guidance::turningMapping(scene, cfg.device.caps)
                      : guidance::WorkspaceMapping::fit(scene.lo, scene.hi, scene.dim, cfg.device.caps);
  gains_ = guidance::gainsInScene(cfg.felt_gains, mapping_);
  guidance::checkGains(cfg.felt_gains, cfg.device.caps);

  auto wants = [&](Method m) { return std::find(methods.begin(), methods.end(), m) != methods.end(); };
  planner_ = std::make_unique<planner::KauthamPlanner>(scene_);
  const bool solved = planner_->solve() == planner::PlanStatus::Solved;
  if (!solved && (wants(Method::Balls) || wants(Method::Channels)))
    throw std::runtime_error("the planner found no solution channel in " + scene_.name + " (" + planner_->message() +
                             "): balls and channels have nothing to guide along");
  if (solved) model_ = planner::makeCellModel(*planner_);
  if (wants(Method::Path)) {
    const double narrowest = solved ? planner::narrowestChannelCell(*planner_)
                                    : std::numeric_limits<double>::infinity();
    const double reach = cfg.wall_reach > 0 ? guidance::guidanceReach(planner_->checker().robotRadius(scene_.dim),
                                                                      cfg.wall_reach, mapping_)
                                            : 0.0;
    prm_path_ = planner::clearSolutionPath(scene_, scene_.init, scene_.goal, cfg.path_clearance, cfg.prm_time_s,
                                           narrowest, std::uint32_t(cfg.seed), reach);
    if (prm_path_.empty())
      throw std::runtime_error("PRM found no solution path in " + scene_.name + " within " +
                               std::to_string(cfg.prm_time_s) + " s");
  }
  std::vector<Cell> channel = solved ? planner::channelCells(*planner_) : std::vector<Cell>{};
  if (turning_) measureHeadingInArc(solved, channel);
  if (solved) {
    balls_.install(channel, guided_.goal, guided_.dim, gains_);
    channels_.install(&model_, gains_);
    have_channel_ = true;
  }
  if (!prm_path_.empty()) {
    path_.install(turning_ ? guided_path_ : prm_path_, gains_);
    have_path_ = true;
  }
  const double longest = (guided_.hi - guided_.lo).head(guided_.dim).maxCoeff();
  goal_tol_ = cfg.goal_tolerance > 0 ? cfg.goal_tolerance : 0.01 * longest;
  operator_ = std::make_unique<haptic::SimulatedOperator>(guided_, mapping_, cfg_.op);
  // Automatic: a minute, or three times the person's own time along a longer route.
  if (cfg_.time_limit_s == 0) cfg_.time_limit_s = std::max(60.0, 3 * operator_->routeTime());
  checker_ = std::make_unique<CollisionChecker>(guided_);
  exit_dirs_ = exitDirections(guided_.dim);
  if (cfg_.wall_reach > 0) clearance_ = guidance::guidanceClearance(*checker_, cfg_.wall_reach, mapping_);
}

// SE2: the heading measured as the arc of the robot's swing, unrolled where neither the channel
// nor the path goes; the device's yaw turns that arc on a lever of the swing's length as the
// hand feels it (the mapping's scale), so a degree of stylus is a degree of robot.
void Experiment::measureHeadingInArc(bool solved, std::vector<Cell>& channel) {
  radius_ = robotSwing(scene_);
  const double ends[2] = {scene_.init.z(), scene_.goal.z()};
  std::vector<double> path;
  for (const Vec3& q : prm_path_) path.push_back(q.z());
  if (solved) {
    cut_ = guidance::unrollCut(model_, ends, path);
  } else {  // no model to keep cells whole: any heading of the finest grid the path leaves alone
    guidance::CellModel none;
    none.dim = 3;
    none.lo.z() = -kPi;
    none.cells.push_back({});
    none.cells.back().size.z() = 2 * kPi / 256;
    cut_ = guidance::unrollCut(none, ends, path);
  }
  guided_ = headingInArc(scene_, radius_, cut_);
  if (solved) model_ = guidance::headingInArc(model_, radius_, cut_);
  for (Cell& c : channel) c = guidance::headingInArc(c, radius_, cut_);
  guided_path_.clear();
  for (const Vec3& q : prm_path_) guided_path_.push_back(guidance::headingInArc(q, radius_, cut_));
  // The arc's zero at init's heading as the guidance unrolled it: one branch of the turn for the
  // device, the person's map and the proxy.
  mapping_.offset.z() = guided_.init.z();
  lever_ = guidance::turningLever(scene_, mapping_);
  cfg_.device = haptic::SimDeviceParams::turning(cfg_.device, lever_, cfg_.torque);
}

Experiment::~Experiment() = default;

void Experiment::setTimeLimit(double seconds) {
  if (!(seconds > 0) || !std::isfinite(seconds)) throw std::invalid_argument("time limit must be > 0 s");
  cfg_.time_limit_s = seconds;
}

guidance::GuidanceMethod* Experiment::method(Method m) noexcept {
  switch (m) {
    case Method::None: return nullptr;
    case Method::Path: return have_path_ ? &path_ : nullptr;
    case Method::Balls: return have_channel_ ? &balls_ : nullptr;
    case Method::Channels: return have_channel_ ? &channels_ : nullptr;
  }
  return nullptr;
}

namespace {
// One trial's loop body: the simulated hand on the simulated device, the method's guidance and,
// with contact on, the proxy that keeps the robot the user sees out of the obstacles. Everything
// is prepared before the loop; tick() allocates nothing, takes no lock and never throws.
struct TrialBody {
  const ExperimentConfig& cfg;
  const Scene& scene;
  const guidance::WorkspaceMapping& mapping;
  CollisionChecker& checker;
  haptic::SimulatedOperator& person;
  haptic::SimulatedDevice& device;
  guidance::GuidanceRenderer& renderer;
  haptic::ContactRenderer* contact;  // nullptr: contact off, the paper's condition
  haptic::TurningAxes* turning;      // SE2: the stylus's yaw is the third axis; nullptr: none
  double radius;                     // SE2: the heading's arc radius, for the logs in radians
  TrialResult& r;
  double goal_tol;
  std::vector<Vec3>& inside;  // colliding configurations (contact off), for the penetration depth
  haptic::ContactEpisodes contacts{cfg.episode_gap_s};
  double next_log = 0;
  Vec3 prev = scene.init;

  Vec3 logged(const Vec3& q) const noexcept { return turning ? guidance::headingInRadians(q, radius) : q; }

  haptic::TickResult tick(double t, double dt) noexcept {
    Vec3 p, v;
    if (turning) {
      turning->read(device, p, v);
    } else {
      device.position(p);
      device.velocity(v);
    }
    const Vec3 qd = mapping.toScene(p), vq = mapping.velocityToScene(v);
    Vec3 fc = Vec3::Zero();  // contact force, device frame
    if (contact) fc = contact->update(qd, v, dt);
    // The robot the user sees: the proxy with contact on, the device's own position without.
    const Vec3 q = contact ? contact->proxy() : qd;
    bool colliding;
    if (contact) {
      colliding = contact->state() == haptic::ContactState::Touching || checker.inCollision(q);
      r.max_penetration_m = std::max(r.max_penetration_m, contact->depth());
    } else {
      colliding = checker.inCollision(q);
      // Depths are found after the loop: an exit search costs hundreds of collision checks.
      if (colliding && inside.size() < inside.capacity()) inside.push_back(q);
    }
    if (contacts.update(colliding, dt) && r.collision_marks.size() < kMaxMarks) r.collision_marks.push_back(logged(q));
    r.collisions = contacts.count();
    const Vec3 f = mapping.forceToDevice(renderer.render(q, vq, dt, fc / mapping.force_scale));
    const Vec3 seen = contact ? mapping.toDevice(q) : p;
    if (turning) {
      turning->write(device, f);
      // No torque: the heading a channel spring would turn the robot to, shown to the person.
      if (!cfg.torque && renderer.method())
        person.showHeading(haptic::shownArc(p.z(), f.z(), cfg.felt_gains.k_c, cfg.device.caps.max_force));
      haptic::stepSimulatedTurningHand(device, person, *turning, p, v, colliding, dt, seen);
    } else {
      device.setForce(f);
      haptic::stepSimulatedHand(device, person, p, v, colliding, dt, seen);
    }
    const Vec3 felt = turning ? turning->felt(device) : device.motorForce();
    r.peak_force_n = std::max(r.peak_force_n, felt.norm());

    r.path_length_m += (q - prev).head(scene.dim).norm();
    prev = q;
    if (t >= next_log && r.trajectory.size() + 1 < r.trajectory.capacity()) {
      r.trajectory.push_back(logged(q));
      r.forces.push_back(felt);
      r.states.push_back(renderer.lastTick().state);
      r.devices.push_back(logged(qd));
      r.parts.push_back(mapping.forceToDevice(renderer.lastTick().parts));
      next_log += 1.0 / cfg.log_rate_hz;
    }
    r.time_s = t;
    if ((q - scene.goal).head(scene.dim).norm() <= goal_tol) {
      r.completed = true;
      r.trajectory.push_back(logged(q));  // the reserve keeps room for this last sample
      return haptic::TickResult::Stop;
    }
    return haptic::TickResult::Continue;
  }
};
}  // namespace

TrialResult Experiment::run(Method m, int trial, Time time) {
  if (m == Method::Path && !have_path_) throw std::logic_error("method path was not prepared");
  if ((m == Method::Balls || m == Method::Channels) && !have_channel_) throw std::logic_error("no channel");
  TrialResult r;
  r.method = m;
  r.trial = trial;

  haptic::SimulatedDevice device(cfg_.device);
  device.addMass(cfg_.op.mass);
  device.open();
  std::optional<haptic::TurningAxes> turning;
  if (turning_) {
    device.addInertia(cfg_.op.mass * lever_ * lever_);  // the hand turns the stylus at the lever's end
    device.place(mapping_.toDevice(guided_.init).cwiseProduct(Vec3(1, 1, 0)));
    turning.emplace(lever_).reset(device);
  } else {
    device.place(mapping_.toDevice(scene_.init));
  }
  guidance::GuidanceRenderer renderer;
  renderer.configure(cfg_.device.caps, gains_, cfg_.engage_ramp_s, mapping_);
  guidance::GuidanceMethod* gm = method(m);
  if (gm) gm->reset();
  renderer.select(gm);
  if (!clearance_.empty()) renderer.setClearance(&clearance_);
  operator_->reset(splitmix(cfg_.seed ^ splitmix(std::uint64_t(trial))));

  const double radius = checker_->robotRadius(scene_.dim);
  const double depthStep = radius / 8, depthTol = radius * 1e-3;
  const std::size_t logCap = std::size_t(cfg_.time_limit_s * cfg_.log_rate_hz) + 4;
  r.trajectory.reserve(logCap);
  r.forces.reserve(logCap);
  r.states.reserve(logCap);
  r.devices.reserve(logCap);
  r.parts.reserve(logCap);
  r.collision_marks.reserve(kMaxMarks);
  haptic::ContactRenderer contact;
  if (cfg_.contact) {
    contact.configure(cfg_.device.caps, mapping_, radius, cfg_.contact_params);
    contact.prepare(*checker_);
    contact.reset(checker_.get(), guided_.init);
  }

  const auto maxTicks = std::uint64_t(std::ceil(cfg_.time_limit_s * 1e9 / double(cfg_.period_ns)));
  std::vector<Vec3> inside;
  if (!cfg_.contact) inside.reserve(std::min<std::size_t>(maxTicks, 1u << 16));
  TrialBody b{cfg_,
              guided_,
              mapping_,
              *checker_,
              *operator_,
              device,
              renderer,
              cfg_.contact ? &contact : nullptr,
              turning ? &*turning : nullptr,
              radius_,
              r,
              goal_tol_,
              inside};
  auto body = [&](std::uint64_t, double t, double dt) { return b.tick(t, dt); };
  if (time == Time::Simulated) {
    haptic::SimClock clock;
    haptic::runDeadlineLoop(clock, cfg_.period_ns, maxTicks, body, r.loop);
  } else {
    haptic::MonotonicClock clock;
    haptic::runDeadlineLoop(clock, cfg_.period_ns, maxTicks, body, r.loop);
  }
  r.ticks = r.loop.ticks;
  for (const Vec3& q : inside)
    r.max_penetration_m = std::max(r.max_penetration_m, exitDepth(*checker_, q, exit_dirs_, depthStep, depthTol));
  r.samples = int(r.trajectory.size());
  return r;
}

}  // namespace ariadne::experiment
