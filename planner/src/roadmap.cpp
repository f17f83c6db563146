#include "ariadne/planner/roadmap.h"

#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace ariadne::planner {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

// A termination condition that stops after n calls: counted steps, where OMPL's timed ones would
// make the result depend on the machine's load.
ob::PlannerTerminationCondition afterCalls(int n) {
  return ob::PlannerTerminationCondition([calls = 0, n]() mutable { return ++calls > n; });
}

// Draws from its own seed, not from OMPL's process-wide sequence of seeds, so that a roadmap does
// not depend on what was planned before it in the process.
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

// The same for SE2: x, y within the bounds, the heading on the whole turn.
class SeededSe2Sampler : public ob::StateSampler {
 public:
  SeededSe2Sampler(const ob::StateSpace* space, std::uint32_t seed) : StateSampler(space) { rng_.setLocalSeed(seed); }
  void sampleUniform(ob::State* st) override {
    const auto& b = space_->as<ob::SE2StateSpace>()->getBounds();
    auto* s = st->as<ob::SE2StateSpace::StateType>();
    s->setXY(rng_.uniformReal(b.low[0], b.high[0]), rng_.uniformReal(b.low[1], b.high[1]));
    s->setYaw(rng_.uniformReal(-M_PI, M_PI));
  }
  void sampleUniformNear(ob::State* st, const ob::State* near, double distance) override {
    const auto* n = near->as<ob::SE2StateSpace::StateType>();
    auto* s = st->as<ob::SE2StateSpace::StateType>();
    s->setXY(rng_.uniformReal(n->getX() - distance, n->getX() + distance),
             rng_.uniformReal(n->getY() - distance, n->getY() + distance));
    s->setYaw(n->getYaw() + rng_.uniformReal(-distance, distance));
    space_->enforceBounds(st);
  }
  void sampleGaussian(ob::State* st, const ob::State* mean, double stdDev) override {
    const auto* m = mean->as<ob::SE2StateSpace::StateType>();
    auto* s = st->as<ob::SE2StateSpace::StateType>();
    s->setXY(rng_.gaussian(m->getX(), stdDev), rng_.gaussian(m->getY(), stdDev));
    s->setYaw(rng_.gaussian(m->getYaw(), stdDev));
    space_->enforceBounds(st);
  }
};

// OMPL's PRM grown in counted steps on the calling thread. PRM::solve grows its roadmap on a
// second thread for as long as the time allows, so its path changed from run to run.
class CountedPrm : public og::PRM {
 public:
  CountedPrm(const ob::SpaceInformationPtr& si, std::uint32_t seed) : PRM(si), seed_(seed) {}

  void clear() override {
    PRM::clear();
    rng_.setLocalSeed(seed_);  // each query from the start of the seed's sequence
  }

  // Needs setup() with the problem definition done. Null when the roadmap has not joined start
  // and goal by `deadline`; the time decides only whether, never which, path comes out.
  ob::PathPtr solveCounted(const ob::State* start, const ob::State* goal,
                           std::chrono::steady_clock::time_point deadline) {
    // OMPL's 2:1 ratio of growing to expanding, in calls of the termination condition.
    constexpr int kGrowSteps = 200, kExpandSteps = 100;
    const Vertex s = addMilestone(si_->cloneState(start));
    const Vertex g = addMilestone(si_->cloneState(goal));
    while (!sameComponent(s, g)) {
      if (std::chrono::steady_clock::now() > deadline) return nullptr;
      growRoadmap(afterCalls(kGrowSteps));
      expandRoadmap(afterCalls(kExpandSteps));
    }
    return constructSolution(s, g);
  }

 private:
  std::uint32_t seed_;
};

// OMPL's simplifier with its own seed.
class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint32_t seed) : PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

}  // namespace

struct RoadmapPlanner::Impl {
  Scene scene;
  CollisionChecker checker;
  RoadmapKind kind;
  std::uint32_t seed;
  std::uint32_t samplers = 0;  // samplers made since the last solve: each gets seed + its number
  std::mutex mutex;            // PRM checks for a solution in a second thread; the checker is not shared-safe
  std::uint64_t checks = 0;
  std::shared_ptr<ob::StateSpace> space;  // R^dim, or SE2 (x, y, yaw) for an SE2 scene
  std::unique_ptr<og::SimpleSetup> setup;

  Impl(const Scene& s, RoadmapKind k, std::uint32_t sd) : scene(s), checker(s), kind(k), seed(sd) {}

  void setQuery(const Eigen::Vector3d& init, const Eigen::Vector3d& goal) {
    setup->clear();
    checks = 0;
    samplers = 0;
    ob::ScopedState<> start(space), end(space);
    for (int a = 0; a < scene.dim; ++a) {
      start[a] = init[a];
      end[a] = goal[a];
    }
    setup->setStartAndGoalStates(start, end);
    setup->setup();
  }

  std::vector<Eigen::Vector3d> points(const og::PathGeometric& path) const {
    std::vector<Eigen::Vector3d> out;
    for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(toQ(path.getState(i)));
    return out;
  }

  Eigen::Vector3d toQ(const ob::State* st) const {
    Eigen::Vector3d q = scene.lo;
    for (int a = 0; a < scene.dim; ++a) q[a] = *space->getValueAddressAtIndex(st, static_cast<unsigned>(a));
    return q;
  }
};

void RoadmapPlanner::seed(unsigned long s) { ompl::RNG::setSeed(s); }

RoadmapPlanner::RoadmapPlanner(const Scene& scene, RoadmapKind kind, double resolution, std::uint32_t seed)
    : impl_(std::make_unique<Impl>(scene, kind, seed)) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  auto& I = *impl_;
  const int translations = scene.translations();
  ob::RealVectorBounds bounds(static_cast<unsigned>(translations));
  for (int a = 0; a < translations; ++a) {
    bounds.setLow(static_cast<unsigned>(a), scene.lo[a]);
    bounds.setHigh(static_cast<unsigned>(a), scene.hi[a]);
  }
  if (scene.topology() == Space::SE2) {
    auto se2 = std::make_shared<ob::SE2StateSpace>();
    se2->setBounds(bounds);
    I.space = se2;
  } else {
    auto rn = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(scene.dim));
    rn->setBounds(bounds);
    I.space = rn;
  }
  I.space->setStateSamplerAllocator([&I](const ob::StateSpace* space) -> ob::StateSamplerPtr {
    if (I.scene.topology() == Space::SE2) return std::make_shared<SeededSe2Sampler>(space, I.seed + I.samplers++);
    return std::make_shared<SeededSampler>(space, I.seed + I.samplers++);
  });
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
  if (kind == RoadmapKind::Prm) I.setup->setPlanner(std::make_shared<CountedPrm>(I.setup->getSpaceInformation(), seed));
  else I.setup->setPlanner(std::make_shared<og::RRTConnect>(I.setup->getSpaceInformation()));
}

RoadmapPlanner::~RoadmapPlanner() = default;

RoadmapResult RoadmapPlanner::solve(const Eigen::Vector3d& init, const Eigen::Vector3d& goal, double seconds) {
  auto& I = *impl_;
  I.setQuery(init, goal);
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus st = I.setup->solve(ob::timedPlannerTerminationCondition(seconds));
  RoadmapResult r;
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.checks = I.checks;
  r.solved = st == ob::PlannerStatus::EXACT_SOLUTION;
  if (r.solved) r.path = I.points(I.setup->getSolutionPath());
  return r;
}

RoadmapResult RoadmapPlanner::solveSeeded(const Eigen::Vector3d& init, const Eigen::Vector3d& goal, double seconds) {
  auto& I = *impl_;
  if (I.kind != RoadmapKind::Prm) throw std::logic_error("solveSeeded: a PRM only");
  I.setQuery(init, goal);
  const auto t0 = std::chrono::steady_clock::now();
  auto& prm = static_cast<CountedPrm&>(*I.setup->getPlanner());
  const auto* pdef = I.setup->getProblemDefinition().get();
  const ob::PathPtr path = prm.solveCounted(
      pdef->getStartState(0), pdef->getGoal()->as<ob::GoalState>()->getState(),
      t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds)));
  RoadmapResult r;
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.checks = I.checks;
  r.solved = path != nullptr;
  if (r.solved) r.path = I.points(*path->as<og::PathGeometric>());
  return r;
}

std::vector<Eigen::Vector3d> RoadmapPlanner::simplify(const std::vector<Eigen::Vector3d>& path) {
  auto& I = *impl_;
  og::PathGeometric g(I.setup->getSpaceInformation());
  ob::ScopedState<> s(I.space);
  for (const auto& q : path) {
    for (int a = 0; a < I.scene.dim; ++a) s[a] = q[a];
    g.append(s.get());
  }
  // Until a pass finds nothing shorter, within a bounded number of the condition's calls.
  constexpr int kMaxSteps = 4000;
  SeededSimplifier(I.setup->getSpaceInformation(), I.seed).simplify(g, afterCalls(kMaxSteps));
  return I.points(g);
}

}  // namespace ariadne::planner

namespace ariadne::planner {

namespace {
// The robot grown by m on every side it moves to: method 1's solution path is planned for it so
// that the path keeps that clearance from the obstacles. In 2-D an upright part grows sideways
// only (a floor it slides over stays out of reach). A mesh becomes its bounding box grown: it
// holds the grown mesh, and a box is what FCL tests fastest.
Scene grownRobot(Scene s, double m) {
  if (m <= 0) return s;
  for (auto& shape : s.robot.shapes) {
    const bool upright = shape.pose.linear().col(2).isApprox(Eigen::Vector3d::UnitZ());
    const double mz = s.planar() && upright ? 0.0 : m;
    switch (shape.kind) {
      case Shape::Kind::Box: shape.size += Eigen::Vector3d(2 * m, 2 * m, 2 * mz); break;
      case Shape::Kind::Sphere:
        if (mz == 0) {  // sideways only: the upright cylinder round the grown sphere's equator
          shape.kind = Shape::Kind::Cylinder;
          shape.length = 2 * shape.radius;
        }
        shape.radius += m;
        break;
      case Shape::Kind::Cylinder:
        shape.radius += m;
        shape.length += 2 * mz;
        break;
      case Shape::Kind::Mesh: {
        Eigen::AlignedBox3d box;
        for (const auto& v : shape.mesh.vertices) box.extend(shape.pose * v);
        if (box.isEmpty()) break;
        const double bz = s.planar() ? 0.0 : m;
        shape.kind = Shape::Kind::Box;
        shape.size = box.sizes() + Eigen::Vector3d(2 * m, 2 * m, 2 * bz);
        shape.pose = Eigen::Translation3d(box.center()) * Eigen::Isometry3d::Identity();
        shape.mesh = {};
        break;
      }
    }
  }
  return s;
}

}  // namespace

std::vector<Eigen::Vector3d> clearSolutionPath(const Scene& scene, const Eigen::Vector3d& init,
                                               const Eigen::Vector3d& goal, double clearance, double seconds,
                                               double narrowest, std::uint32_t seed, double prefer) {
  const Eigen::AlignedBox3d rb = CollisionChecker(scene).robotBox();
  double radius = std::numeric_limits<double>::infinity();
  for (int a = 0; a < scene.translations(); ++a) radius = std::min(radius, rb.sizes()[a] / 2);
  const double wanted = clearance * radius;
  // A passage narrower than twice the wanted clearance closes to the grown robot; before the
  // true robot (whose taut path grazes the corners) try what the narrowest free cell allows:
  // that cell's centre is half its width from every obstacle.
  const double fits = std::isfinite(narrowest) && narrowest > 0 ? 0.45 * narrowest : 0.0;
  std::vector<double> ladder{wanted};
  if (std::isfinite(prefer) && prefer > wanted) ladder.insert(ladder.begin(), prefer);
  if (fits > 0 && fits < wanted) ladder.push_back(fits);
  ladder.push_back(0.0);
  for (double grow : ladder) {
    const Scene s = grownRobot(scene, grow);
    CollisionChecker check(s);
    if (check.inCollision(init) || check.inCollision(goal)) continue;
    RoadmapPlanner prm(s, RoadmapKind::Prm, 0, seed);
    auto r = prm.solveSeeded(init, goal, seconds / 2);
    if (r.solved) return prm.simplify(r.path);
  }
  return {};
}

}  // namespace ariadne::planner
