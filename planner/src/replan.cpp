// The warm replans: a new goal or init on the same cells, and a rebuild of the cells near an
// obstacle that moved or, in SE3, near every obstacle when the slice's orientation changes.
#include <chrono>
#include <stdexcept>

#include "ariadne/planner/planner.h"
#include "elapsed.h"

namespace ariadne::planner {

PlanStatus KauthamPlanner::setGoal(const Eigen::Vector3d& goalIn, const Termination& stop) {
  const Eigen::Vector3d goal = wrapped(scene(), goalIn);
  if (!built_) {
    goal_ = goal;
    return solve(stop);
  }
  if (!checkQuery(goal, "goal")) return status_;
  goal_ = goal;
  return settle(stop, false, 0.0);
}

PlanStatus KauthamPlanner::setInit(const Eigen::Vector3d& initIn) {
  const Eigen::Vector3d init = wrapped(scene(), initIn);
  if (!checkQuery(init, "init")) return status_;
  init_ = init;
  if (!built_) return solve();
  return settle(Termination::never(), false, 0.0);
}

PlanStatus KauthamPlanner::moveObstacle(std::size_t index, const Eigen::Isometry3d& pose, const Termination& stop) {
  Eigen::AlignedBox3d changed = checker_.cObstacleBox(index);  // throws for a bad index
  for (auto* c : checkers_) c->setObstaclePose(index, pose);
  changed.extend(checker_.cObstacleBox(index));
  return rebuildFor({&changed, 1}, "after the obstacle moved", stop);
}

PlanStatus KauthamPlanner::setOrientation(const Eigen::Vector3d& rpy, const Termination& stop) {
  if (scene().topology() != Space::SE3)
    throw std::invalid_argument("setOrientation: only an SE3 scene is planned at an orientation");
  if (!rpy.allFinite()) throw std::invalid_argument("setOrientation: a non-finite orientation");
  // Each obstacle's C-box at the old orientation and at the new: a cell that meets neither is
  // free at both, and keeps its class.
  std::vector<Eigen::AlignedBox3d> changed;
  const std::size_t n = scene().obstacles.size();
  for (std::size_t i = 0; i < n; ++i) changed.push_back(checker_.cObstacleBox(i));
  for (auto* c : checkers_) c->setOrientation(rpyRotation(rpy));
  for (std::size_t i = 0; i < n; ++i) changed[i].extend(checker_.cObstacleBox(i));
  orientation_ = rpy;
  return rebuildFor(changed, "at the new orientation", stop);
}

PlanStatus KauthamPlanner::rebuildFor(std::span<const Eigen::AlignedBox3d> changed, const char* what,
                                      const Termination& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!built_) return solve(stop);
  if (checker_.inCollision(init_) || checker_.inCollision(goal_)) {
    // Still rebuild: the model must match the world even when the query became invalid. Cut
    // short, the tree is not whole: the next query plans afresh.
    if (dec_.rebuild(checkers_, changed, stop) != PlanStatus::Solved) built_ = false;
    status_ = PlanStatus::InvalidQuery;
    message_ = std::string(what) + ", init or goal is in collision";
    return status_;
  }
  status_ = dec_.rebuild(checkers_, changed, stop);
  if (status_ != PlanStatus::Solved) {
    built_ = false;
    message_ = "the decomposition could not be rebuilt: " + std::string(toString(status_));
    return status_;
  }
  return settle(stop, true, msSince(t0));
}

}  // namespace ariadne::planner
