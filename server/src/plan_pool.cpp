#include "plan_pool.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

#include "ariadne/guidance/clearance.h"
#include "ariadne/guidance/heading.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/roadmap.h"

namespace ariadne::server {

namespace {
// The angle between two orientations given as rpy, radians.
double turnBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Quaterniond(rpyRotation(a)).angularDistance(Eigen::Quaterniond(rpyRotation(b)));
}
}  // namespace

// Whether `pl` is the plan for (goal, with_path) at the slice `rpy` (SE3, to `tol` radians).
bool PlanPool::serves(const Plan& pl, const Eigen::Vector3d& goal, bool with_path, const Eigen::Vector3d& rpy,
                      double tol) const {
  return pl.with_path == with_path && (pl.planner->goal() - goal).norm() <= 1e-12 &&
         (scene_.topology() != Space::SE3 || turnBetween(pl.planner->orientation(), rpy) <= tol);
}

PlanPool::PlanPool(const Scene& scene, double slice_step_deg)
    : scene_(scene), slice_step_(slice_step_deg * kRadPerDeg) {
  for (const auto& o : scene.obstacles) original_poses_.push_back(o.pose);
}

void PlanPool::start() {
  thread_ = std::thread([this] { worker(); });
}

void PlanPool::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> l(jobs_mutex_);
    stopping_ = true;
  }
  jobs_cv_.notify_all();
  thread_.join();
}

void PlanPool::post(Job j) {
  {
    std::lock_guard<std::mutex> l(jobs_mutex_);
    if (j.kind == Job::Refine || j.kind == Job::Orient) {
      // One waiting refinement (slice) a session, at its newest place (orientation); none while
      // the queue is half full, so that requests from poses can never fill it for the jobs
      // people ask for.
      for (Job& w : jobs_)
        if (w.kind == j.kind && w.session == j.session) {
          w.v = j.v;
          return;
        }
      if (jobs_.size() >= kMaxJobs / 2) return;
    }
    if (jobs_.size() >= kMaxJobs && j.kind != Job::Open && j.kind != Job::Close) {
      spdlog::warn("session {}: request dropped, {} jobs already waiting", j.session, jobs_.size());
      return;
    }
    jobs_.push_back(std::move(j));
  }
  jobs_cv_.notify_one();
}

bool PlanPool::full() const {
  std::lock_guard<std::mutex> l(jobs_mutex_);
  return jobs_.size() >= kMaxJobs;
}

Snapshot PlanPool::snapshot(std::uint64_t session) const {
  std::lock_guard<std::mutex> l(snap_mutex_);
  auto it = snapshots_.find(session);
  return it == snapshots_.end() ? Snapshot{} : it->second;
}

void PlanPool::republish(std::uint64_t session, const std::shared_ptr<const PlanData>& data) {
  std::lock_guard<std::mutex> l(snap_mutex_);
  auto& view = snapshots_[session];
  view = Snapshot{data, view.epoch + 1};
}

// Plans the published state of `pl` and hands it to every session of the plan.
void PlanPool::publish(Plan& pl, bool keep_path) {
  auto& P = *pl.planner;
  auto d = std::make_shared<PlanData>();
  d->solved = P.status() == planner::PlanStatus::Solved;
  d->message = P.message();
  d->goal = P.goal();
  if (scene_.topology() == Space::SE3) d->slice = Eigen::Quaterniond(rpyRotation(P.orientation()));
  for (std::size_t i = 0; i < scene_.obstacles.size(); ++i)
    if (!scene_.obstacles[i].pose.isApprox(original_poses_[i], 1e-12))
      d->moved.push_back({std::uint32_t(i), scene_.obstacles[i].pose});
  if (d->solved) {
    d->model = planner::makeCellModel(P);
    if (refinesAlongChannel(P.scene())) {
      d->undecided.resize(d->model.size());
      for (std::size_t c = 0; c < d->undecided.size(); ++c) d->undecided[c] = P.undecided(std::int32_t(c));
    }
    if (keep_path && pl.data) {
      d->path = pl.data->path;
    } else if (pl.with_path) {
      // One path serves every session of the plan, whatever its device: it keeps the wall
      // penalty's reach at the default (Omni-class) device's scale where the passages leave room.
      const Scene& sc = P.scene();
      const double reach =
          guidance::guidanceReach(P.checker().robotRadius(sc.dim), 0.5,
                                  guidance::WorkspaceMapping::fit(sc.lo, sc.hi, sc.dim, DeviceCapabilities{}));
      d->path = planner::clearSolutionPath(sc, P.init(), P.goal(), 0.5, 5.0, planner::narrowestChannelCell(P), 1,
                                           reach);
    }
  }
  if (d->solved && scene_.topology() == Space::SE2) {
    const double ends[2] = {P.init().z(), P.goal().z()};
    std::vector<double> path;
    for (const auto& q : d->path) path.push_back(q.z());
    try {
      d->heading_cut = guidance::unrollCut(d->model, ends, path);
    } catch (const std::runtime_error& e) {  // a channel once round: nothing the guidance can unroll
      d->solved = false;
      d->message = e.what();
    }
  }
  pl.data = std::move(d);
  for (std::uint64_t s : pl.sessions) republish(s, pl.data);
}

void PlanPool::leave(std::uint64_t session) {
  auto it = plan_of_.find(session);
  if (it == plan_of_.end()) return;
  auto p = plans_.find(it->second);
  plan_of_.erase(it);
  if (p == plans_.end()) return;
  p->second.sessions.erase(session);
  if (p->second.sessions.empty()) plans_.erase(p);
}

// Moves `session` to the plan for (goal, with_path): an existing one, or a new one planned now.
// With must_solve, a goal no plan reaches leaves the session where it was and returns false.
bool PlanPool::join(std::uint64_t session, const Eigen::Vector3d& goal, bool with_path, bool must_solve,
                    const std::optional<Eigen::Vector3d>& slice) {
  const Eigen::Vector3d at = slice.value_or(scene_.init_rpy);
  for (auto& [id, pl] : plans_) {
    if (!serves(pl, goal, with_path, at, 1e-9)) continue;
    if (must_solve && !(pl.data && pl.data->solved)) return false;
    if (plan_of_.count(session) && plan_of_.at(session) == id) return true;
    leave(session);
    pl.sessions.insert(session);
    plan_of_[session] = id;
    republish(session, pl.data);
    return true;
  }
  Plan pl;
  Scene sc = scene_;
  if (scene_.topology() == Space::SE3) sc.init_rpy = at;
  pl.planner = std::make_unique<planner::KauthamPlanner>(sc, 1);
  pl.planner->solve();
  cold_plans_.fetch_add(1, std::memory_order_relaxed);
  if ((pl.planner->goal() - goal).norm() > 1e-12) pl.planner->setGoal(goal);
  if (must_solve && pl.planner->status() != planner::PlanStatus::Solved) return false;
  leave(session);
  pl.with_path = with_path;
  pl.sessions.insert(session);
  const std::uint64_t id = next_plan_++;
  plan_of_[session] = id;
  publish(plans_.emplace(id, std::move(pl)).first->second);
  return true;
}

void PlanPool::worker() {
  for (;;) {
    Job j;
    {
      std::unique_lock<std::mutex> l(jobs_mutex_);
      jobs_cv_.wait(l, [&] { return stopping_ || !jobs_.empty(); });
      if (stopping_) return;
      j = std::move(jobs_.front());
      jobs_.pop_front();
    }
    const auto t0 = std::chrono::steady_clock::now();
    try {
      runJob(j);
    } catch (const std::exception& ex) {  // a request the planner cannot take must not stop the server
      spdlog::error("worker: job {} for session {} failed: {}", int(j.kind), j.session, ex.what());
    }
    spdlog::debug("worker: job {} for session {} in {:.1f} ms ({} plans)", int(j.kind), j.session,
                  std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
                  plans_.size());
  }
}

PlanPool::Plan* PlanPool::planOf(std::uint64_t session) {
  auto it = plan_of_.find(session);
  return it == plan_of_.end() ? nullptr : &plans_.at(it->second);
}

std::vector<PlanPool::Notice> PlanPool::takeNotices() {
  std::lock_guard<std::mutex> l(snap_mutex_);
  return std::exchange(notices_, {});
}

void PlanPool::notice(std::uint64_t session, std::string reason) {
  spdlog::warn("session {}: {}", session, reason);
  std::lock_guard<std::mutex> l(snap_mutex_);
  if (notices_.size() < kMaxJobs) notices_.push_back({session, std::move(reason)});
}

// Why `goal` cannot be planned for, or "" when it can be tried.
std::string PlanPool::goalProblem(Plan& pl, const Eigen::Vector3d& goal) {
  for (int k = 0; k < scene_.dim; ++k)
    if (goal[k] < scene_.lo[k] || goal[k] > scene_.hi[k]) return "goal outside the scene's bounds";
  if (pl.planner->checker().inCollision(goal)) return "goal inside an obstacle";
  return {};
}

// A goal is checked before any plan changes: one the robot cannot be at, or that no path
// reaches, is refused to its sender and leaves every plan, shared or not, as it was.
void PlanPool::onGoal(const Job& j) {
  Plan* pl = planOf(j.session);
  if (!pl) return;
  char at[96];
  std::snprintf(at, sizeof at, " (%g, %g, %g)", j.v.x(), j.v.y(), j.v.z());
  if (const std::string why = goalProblem(*pl, j.v); !why.empty()) {
    notice(j.session, "goal refused: " + why + at);
    return;
  }
  const bool shared = pl->sessions.size() != 1 || std::any_of(plans_.begin(), plans_.end(), [&](const auto& kv) {
                        return serves(kv.second, j.v, pl->with_path, pl->planner->orientation(), 1e-9);
                      });
  if (shared) {
    if (!join(j.session, j.v, pl->with_path, true, pl->planner->orientation()))
      notice(j.session, std::string("goal refused: no path reaches it") + at);
    return;
  }
  const Eigen::Vector3d old = pl->planner->goal();
  if (pl->planner->setGoal(j.v) != planner::PlanStatus::Solved) {  // its own plan: one triangular solve re-targets it
    const std::string why = pl->planner->message();
    pl->planner->setGoal(old);
    notice(j.session, "goal refused: " + why + at);
    return;
  }
  publish(*pl);
}

void PlanPool::onMethod(const Job& j) {
  Plan* pl = planOf(j.session);
  if (!pl) return;
  const bool with_path = j.method == wire::METHOD_PATH;
  if (with_path != pl->with_path) join(j.session, pl->planner->goal(), with_path, false, pl->planner->orientation());
  else republish(j.session, pl->data);  // the same plan: a new epoch, a fresh window for the method
}

// A user out of the refined corridor: the cells on the way from them to the goal are refined,
// and every session of the plan gets the new model (its path stays: the query is the same).
void PlanPool::onRefine(const Job& j) {
  Plan* pl = planOf(j.session);
  if (!pl) return;
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t before = pl->planner->decomposition().leafCount();
  bool changed = false;
  // A budget a request: what it refined by then stays, and the next pose there asks again.
  pl->planner->refineAt(j.v, changed, planner::Termination::after(kRefineBudget));
  if (!changed) return;
  spdlog::info("session {}: refined from ({:.4g}, {:.4g}, {:.4g}): {} cells, was {}, in {:.1f} ms", j.session, j.v.x(),
               j.v.y(), j.v.z(), pl->planner->decomposition().leafCount(), before,
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  publish(*pl, true);
}

// An SE3 session whose object turned beyond the step from its plan's slice: to a plan at the
// new orientation. Another plan within the step serves it as it is; its own plan, shared with
// nobody, is re-planned warm (only the cells whose class can change); else a new plan, cold.
// A slice with no path is published unsolved: no windows until the object turns back or on.
void PlanPool::onOrient(const Job& j) {
  Plan* pl = planOf(j.session);
  if (!pl || scene_.topology() != Space::SE3 || !j.v.allFinite()) return;
  if (turnBetween(pl->planner->orientation(), j.v) <= slice_step_) return;  // a re-plan already followed it
  for (auto& [id, other] : plans_)
    if (&other != pl && serves(other, pl->planner->goal(), pl->with_path, j.v, slice_step_ / 2)) {
      join(j.session, other.planner->goal(), other.with_path, false, other.planner->orientation());
      return;
    }
  const auto t0 = std::chrono::steady_clock::now();
  const bool warm = pl->sessions.size() == 1;
  if (!warm) {
    join(j.session, pl->planner->goal(), pl->with_path, false, j.v);
  } else {
    pl->planner->setOrientation(j.v);
    warm_slices_.fetch_add(1, std::memory_order_relaxed);
    publish(*pl);
  }
  const Plan* now = planOf(j.session);
  const bool solved = now && now->data && now->data->solved;
  spdlog::info("session {}: slice re-planned {} at rpy ({:.4f}, {:.4f}, {:.4f}) in {:.1f} ms{}", j.session,
               warm ? "warm" : "cold", j.v.x(), j.v.y(), j.v.z(),
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
               solved ? "" : ": no path at this orientation");
  if (!solved) notice(j.session, "no path at this orientation: turn the object back or on");
}

void PlanPool::runJob(const Job& j) {
  switch (j.kind) {
    case Job::Open: join(j.session, scene_.goal, j.method == wire::METHOD_PATH); break;
    case Job::Goal: onGoal(j); break;
    case Job::Method: onMethod(j); break;
    case Job::Refine: onRefine(j); break;
    case Job::Orient: onOrient(j); break;
    case Job::Obstacle:  // one world: every plan changes
      scene_.obstacles.at(j.obstacle).pose = j.pose;
      for (auto& [id, pl] : plans_) {
        pl.planner->moveObstacle(j.obstacle, j.pose);
        publish(pl);
      }
      break;
    case Job::Close: {
      leave(j.session);
      std::lock_guard<std::mutex> l(snap_mutex_);
      snapshots_.erase(j.session);
      break;
    }
  }
}

}  // namespace ariadne::server
