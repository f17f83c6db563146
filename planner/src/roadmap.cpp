#include "ariadne/planner/roadmap.h"

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <mutex>

namespace ariadne::planner {

namespace ob = ompl::base;
namespace og = ompl::geometric;

struct RoadmapPlanner::Impl {
  Scene scene;
  CollisionChecker checker;
  std::mutex mutex;  // PRM checks for a solution in a second thread; the checker is not shared-safe
  std::uint64_t checks = 0;
  std::shared_ptr<ob::RealVectorStateSpace> space;
  std::unique_ptr<og::SimpleSetup> setup;

  explicit Impl(const Scene& s) : scene(s), checker(s) {}

  Eigen::Vector3d toQ(const ob::State* st) const {
    const auto* v = st->as<ob::RealVectorStateSpace::StateType>();
    Eigen::Vector3d q = scene.lo;
    for (int a = 0; a < scene.dim; ++a) q[a] = v->values[a];
    return q;
  }
};

void RoadmapPlanner::seed(unsigned long s) { ompl::RNG::setSeed(s); }

RoadmapPlanner::RoadmapPlanner(const Scene& scene, RoadmapKind kind, double resolution)
    : impl_(std::make_unique<Impl>(scene)) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  auto& I = *impl_;
  I.space = std::make_shared<ob::RealVectorStateSpace>(scene.dim);
  ob::RealVectorBounds bounds(scene.dim);
  for (int a = 0; a < scene.dim; ++a) {
    bounds.setLow(a, scene.lo[a]);
    bounds.setHigh(a, scene.hi[a]);
  }
  I.space->setBounds(bounds);
  I.setup = std::make_unique<og::SimpleSetup>(I.space);
  I.setup->setStateValidityChecker([&I](const ob::State* st) {
    std::lock_guard<std::mutex> lock(I.mutex);
    ++I.checks;
    return !I.checker.inCollision(I.toQ(st));
  });
  const double extent = I.space->getMaximumExtent();
  if (resolution <= 0) {
    resolution = 0.5 * scene.finestCell();
  }
  I.setup->getSpaceInformation()->setStateValidityCheckingResolution(resolution / extent);
  if (kind == RoadmapKind::Prm) I.setup->setPlanner(std::make_shared<og::PRM>(I.setup->getSpaceInformation()));
  else I.setup->setPlanner(std::make_shared<og::RRTConnect>(I.setup->getSpaceInformation()));
}

RoadmapPlanner::~RoadmapPlanner() = default;

RoadmapResult RoadmapPlanner::solve(const Eigen::Vector3d& init, const Eigen::Vector3d& goal, double seconds) {
  auto& I = *impl_;
  I.setup->clear();
  I.checks = 0;
  ob::ScopedState<> start(I.space), end(I.space);
  for (int a = 0; a < I.scene.dim; ++a) {
    start[a] = init[a];
    end[a] = goal[a];
  }
  I.setup->setStartAndGoalStates(start, end);
  I.setup->setup();
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus st = I.setup->solve(ob::timedPlannerTerminationCondition(seconds));
  RoadmapResult r;
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.checks = I.checks;
  r.solved = st == ob::PlannerStatus::EXACT_SOLUTION;
  if (r.solved) {
    og::PathGeometric path = I.setup->getSolutionPath();
    for (const auto* s : path.getStates()) r.path.push_back(I.toQ(s));
  }
  return r;
}

std::vector<Eigen::Vector3d> RoadmapPlanner::simplify(const std::vector<Eigen::Vector3d>& path, double seconds) {
  auto& I = *impl_;
  og::PathGeometric g(I.setup->getSpaceInformation());
  ob::ScopedState<> s(I.space);
  for (const auto& q : path) {
    for (int a = 0; a < I.scene.dim; ++a) s[a] = q[a];
    g.append(s.get());
  }
  og::PathSimplifier simplifier(I.setup->getSpaceInformation());
  simplifier.simplify(g, ob::timedPlannerTerminationCondition(seconds));
  std::vector<Eigen::Vector3d> out;
  for (const auto* st : g.getStates()) out.push_back(I.toQ(st));
  return out;
}

}  // namespace ariadne::planner

namespace ariadne::planner {

namespace {
// The robot grown by m on every side (meshes stay as they are): method 1's solution path is
// planned for it so that the path keeps that clearance from the obstacles.
Scene grownRobot(Scene s, double m) {
  for (auto& shape : s.robot.shapes) {
    switch (shape.kind) {
      case Shape::Kind::Box: shape.size.array() += 2 * m; break;
      case Shape::Kind::Sphere: shape.radius += m; break;
      case Shape::Kind::Cylinder:
        shape.radius += m;
        shape.length += 2 * m;
        break;
      case Shape::Kind::Mesh: break;
    }
  }
  return s;
}

}  // namespace

std::vector<Eigen::Vector3d> clearSolutionPath(const Scene& scene, const Eigen::Vector3d& init,
                                               const Eigen::Vector3d& goal, double clearance, double seconds,
                                               double narrowest) {
  const Eigen::AlignedBox3d rb = CollisionChecker(scene).robotBox();
  double radius = std::numeric_limits<double>::infinity();
  for (int a = 0; a < scene.dim; ++a) radius = std::min(radius, rb.sizes()[a] / 2);
  const double wanted = clearance * radius;
  // A passage narrower than twice the wanted clearance closes to the grown robot; before the
  // true robot (whose taut path grazes the corners) try what the narrowest free cell allows:
  // that cell's centre is half its width from every obstacle.
  const double fits = std::isfinite(narrowest) && narrowest > 0 ? 0.45 * narrowest : 0.0;
  std::vector<double> ladder{wanted};
  if (fits > 0 && fits < wanted) ladder.push_back(fits);
  ladder.push_back(0.0);
  for (double grow : ladder) {
    const Scene s = grownRobot(scene, grow);
    CollisionChecker check(s);
    if (check.inCollision(init) || check.inCollision(goal)) continue;
    RoadmapPlanner prm(s, RoadmapKind::Prm);
    auto r = prm.solve(init, goal, seconds / 2);
    if (r.solved) return prm.simplify(r.path, std::min(1.0, seconds / 4));
  }
  return {};
}

}  // namespace ariadne::planner
