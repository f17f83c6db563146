#pragma once
// The server's planning worker: one thread that owns every planner, so that N sessions on one
// goal plan once and hold one model. The network thread posts jobs (open, goal, obstacle, method,
// close) and reads each session's snapshot, an immutable plan and the session's own epoch.
#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/cell_model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/wire/channel_codec.h"

namespace ariadne::server {

// One plan's published state, shared by every session with the same goal and method needs.
// Immutable once published.
struct PlanData {
  guidance::CellModel model;
  std::vector<Eigen::Vector3d> path;       // method 1
  std::vector<wire::MovedObstacle> moved;  // obstacles away from where the scene file has them
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  bool solved = false;
  std::string message;
  // SE3: the orientation the plan's C-obstacles were built for (its slice).
  std::optional<Eigen::Quaterniond> slice;
  // SE2: the heading the guidance unrolls the turn at, which the channel and path never cross.
  std::optional<double> heading_cut;
  // Refined along the channel: per cell, whether it is undecided (empty with the full build).
  std::vector<std::uint8_t> undecided;
  // A user in cell c asks for a refinement there: c is undecided, or passable with no way on.
  bool refinable(std::int32_t c) const noexcept {
    if (undecided.empty() || c < 0 || std::size_t(c) >= undecided.size()) return false;
    return undecided[c] != 0 || (model.passable(c) && !std::isfinite(model.cells[c].potential));
  }
};

// What one session reads now: its plan's data and its own epoch, which grows by one with every
// change the session sees (a new plan, the same plan republished), so that it never goes back.
struct Snapshot {
  std::shared_ptr<const PlanData> plan;
  std::uint64_t epoch = 0;
  explicit operator bool() const noexcept { return plan != nullptr; }
  const PlanData* operator->() const noexcept { return plan.get(); }
};

struct Job {
  enum Kind : std::uint8_t { Open, Goal, Obstacle, Method, Close, Refine, Orient } kind;
  std::uint64_t session = 0;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  // goal, refinement point, or (Orient) the slice's rpy
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::size_t obstacle = 0;
  wire::Method method = wire::METHOD_CHANNELS;
};

class PlanPool {
 public:
  // slice_step_deg: an SE3 session whose object turned this far from its plan's slice is moved
  // to a plan at its orientation (its own plan re-planned warm, or a new one).
  explicit PlanPool(const Scene& scene, double slice_step_deg = 5);
  double sliceStepRad() const noexcept { return slice_step_; }
  ~PlanPool() { stop(); }
  PlanPool(const PlanPool&) = delete;
  PlanPool& operator=(const PlanPool&) = delete;

  void start();  // the worker thread; throws std::system_error when it cannot be made
  void stop();   // idempotent; a job under way is finished first

  // Network thread: queues a job. Sessions open and close always; requests beyond kMaxJobs
  // waiting are dropped (logged), so a flood of requests cannot grow the queue without bound.
  static constexpr std::size_t kMaxJobs = 256;
  // The planning time one refinement on request may take.
  static constexpr std::chrono::milliseconds kRefineBudget{50};
  void post(Job j);
  bool full() const;  // kMaxJobs waiting: planning is behind
  // Any thread: the session's snapshot now (empty before its first plan).
  Snapshot snapshot(std::uint64_t session) const;
  // A request the worker refused, for the network thread to tell its sender.
  struct Notice {
    std::uint64_t session = 0;
    std::string reason;
  };
  std::vector<Notice> takeNotices();
  // Any thread: plans made from scratch (a new goal, method or slice no plan had), and slices
  // re-planned warm on a session's own plan.
  std::uint64_t coldPlans() const noexcept { return cold_plans_.load(std::memory_order_relaxed); }
  std::uint64_t warmSlices() const noexcept { return warm_slices_.load(std::memory_order_relaxed); }

 private:
  // A planner and the sessions that share it (worker only).
  struct Plan {
    std::unique_ptr<planner::KauthamPlanner> planner;
    bool with_path = false;  // method 1's path is planned too
    std::set<std::uint64_t> sessions;
    std::shared_ptr<const PlanData> data;
  };
  void worker();
  void runJob(const Job& j);
  // keep_path: the cells changed but not the query (a refinement on request), so method 1's
  // path stands.
  void publish(Plan& pl, bool keep_path = false);
  void leave(std::uint64_t session);
  // slice: the SE3 orientation's rpy the plan is at (nullopt: the scene's init orientation).
  bool join(std::uint64_t session, const Eigen::Vector3d& goal, bool with_path, bool must_solve = false,
            const std::optional<Eigen::Vector3d>& slice = std::nullopt);
  bool serves(const Plan& pl, const Eigen::Vector3d& goal, bool with_path, const Eigen::Vector3d& rpy,
              double tol) const;
  std::string goalProblem(Plan& pl, const Eigen::Vector3d& goal);
  void notice(std::uint64_t session, std::string reason);
  void republish(std::uint64_t session, const std::shared_ptr<const PlanData>& data);  // takes snap_mutex_
  Plan* planOf(std::uint64_t session);
  void onGoal(const Job& j);
  void onMethod(const Job& j);
  void onRefine(const Job& j);
  void onOrient(const Job& j);

  Scene scene_;                                    // worker only once started
  double slice_step_;                              // radians
  std::vector<Eigen::Isometry3d> original_poses_;  // as the scene file has them
  // Network thread ↔ worker.
  mutable std::mutex jobs_mutex_;
  std::condition_variable jobs_cv_;
  std::deque<Job> jobs_;
  bool stopping_ = false;
  mutable std::mutex snap_mutex_;
  std::map<std::uint64_t, Snapshot> snapshots_;
  std::vector<Notice> notices_;  // under snap_mutex_
  // Worker only.
  std::map<std::uint64_t, Plan> plans_;
  std::map<std::uint64_t, std::uint64_t> plan_of_;  // session → plan
  std::uint64_t next_plan_ = 1;
  std::atomic<std::uint64_t> cold_plans_{0}, warm_slices_{0};
  std::thread thread_;
};

}  // namespace ariadne::server
