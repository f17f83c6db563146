#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/roadmap.h"
#include "test_support.h"

using ariadne::CellClass;
using ariadne::planner::KauthamPlanner;
using ariadne::planner::PlanStatus;
using ariadne::planner::Termination;

namespace {

ariadne::Scene wallScene(bool blocked = false, int depth = 7) {
  // A wall across the middle with a gap on the right (or none).
  const std::string wall = blocked ? "<box size='1.0 0.06 0.2' xyz='0.5 0.5 0'/>"
                                   : "<box size='0.8 0.06 0.2' xyz='0.4 0.5 0'/>";
  return ariadne::parseScene(
      "<scene name='w' dim='2'><bounds min='0 0' max='1 1' z='0'/>"
      "<robot name='r'><cylinder radius='0.03' length='0.05'/></robot>"
      "<obstacle name='wall'>" +
          wall +
          "</obstacle>"
          "<obstacle name='post'><box size='0.1 0.1 0.2' xyz='0.3 0.25 0'/></obstacle>"
          "<query init='0.1 0.1' goal='0.15 0.85'/><planner max-depth='" +
          std::to_string(depth) + "'/></scene>",
      "w.xml");
}

void expectValidChannel(const KauthamPlanner& p) {
  const auto& ch = p.channel();
  ASSERT_GE(ch.size(), 2u);
  const auto& s = p.scene();
  EXPECT_TRUE(p.cell(ch.front()).contains(p.init(), s.dim));
  EXPECT_TRUE(p.cell(ch.back()).contains(p.goal(), s.dim));
  for (std::size_t k = 0; k < ch.size(); ++k) {
    EXPECT_EQ(p.cellClass(ch[k]), CellClass::Channel);
    EXPECT_TRUE(p.passable(ch[k]));
    if (k == 0) continue;
    auto nb = p.decomposition().neighbours(ch[k - 1]);
    EXPECT_NE(std::find(nb.begin(), nb.end(), ch[k]), nb.end())
        << "channel cells " << k - 1 << ", " << k << " not adjacent";
    EXPECT_LT(p.potentials()[ch[k]], p.potentials()[ch[k - 1]]);
  }
  EXPECT_EQ(p.potentials()[ch.back()], 0.0);
}

}  // namespace

TEST(Planner, ChannelDescendsFromInitToGoal) {
  KauthamPlanner p(wallScene());
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  expectValidChannel(p);
  // The wall leaves a gap only at x > 0.8: the channel must pass there.
  bool throughGap = false;
  for (auto c : p.channel()) {
    const auto cell = p.cell(c);
    throughGap |= cell.centre.x() > 0.8 && std::fabs(cell.centre.y() - 0.5) <= 0.5 * cell.size.y();
  }
  EXPECT_TRUE(throughGap);
  EXPECT_EQ(p.stats().stalled_cells, 0u);
  EXPECT_EQ(p.stats().cells, p.stats().cells_free + p.stats().cells_mixed + p.stats().cells_obstacle);
}

TEST(Planner, NextCellFollowsTheChannelAndLocalChannelsReachTheGoalFromAnywhere) {
  KauthamPlanner p(wallScene());
  ASSERT_EQ(p.solve(), PlanStatus::Solved);
  const auto& ch = p.channel();
  for (std::size_t k = 0; k + 1 < ch.size(); ++k) EXPECT_EQ(p.nextCell(ch[k]), ch[k + 1]);
  EXPECT_EQ(p.nextCell(p.goalCell()), ariadne::planner::Decomposition::kNone);
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(p.decomposition().leafCount()); ++i) {
    if (!p.passable(i)) {
      EXPECT_EQ(p.cellClass(i), CellClass::Obstacle);
      continue;
    }
    auto local = p.localChannel(i);
    ASSERT_FALSE(local.empty()) << "no local channel from free cell " << i;
    EXPECT_EQ(local.back(), p.goalCell());
    for (auto c : local) EXPECT_TRUE(p.passable(c));
  }
}

TEST(Planner, NoChannelWhenInitAndGoalAreSeparated) {
  KauthamPlanner p(wallScene(true));
  EXPECT_EQ(p.solve(), PlanStatus::NoChannel);
  EXPECT_TRUE(p.channel().empty());
  EXPECT_NE(p.message().find("not connected"), std::string::npos) << p.message();
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(p.decomposition().leafCount()); ++i)
    EXPECT_NE(p.cellClass(i), CellClass::Channel);
}

TEST(Planner, QueryInCollisionIsInvalid) {
  auto s = wallScene();
  s.init = Eigen::Vector3d(0.3, 0.5, 0);
  KauthamPlanner p(s);
  EXPECT_EQ(p.solve(), PlanStatus::InvalidQuery);
  EXPECT_NE(p.message().find("init (0.3, 0.5) is in collision"), std::string::npos) << p.message();
  KauthamPlanner q(wallScene());
  ASSERT_EQ(q.solve(), PlanStatus::Solved);
  EXPECT_EQ(q.setGoal({0.3, 0.25, 0}), PlanStatus::InvalidQuery);
}

TEST(Planner, WarmGoalMoveEqualsAColdPlan) {
  KauthamPlanner warm(wallScene());
  ASSERT_EQ(warm.solve(), PlanStatus::Solved);
  const auto checksBefore = warm.checker().collisionQueries() + warm.checker().distanceQueries();
  const Eigen::Vector3d g2(0.9, 0.9, 0);
  ASSERT_EQ(warm.setGoal(g2), PlanStatus::Solved);
  EXPECT_EQ(warm.checker().collisionQueries() + warm.checker().distanceQueries(), checksBefore + 1)
      << "a goal move should cost one collision check (the goal itself), not a new decomposition";
  auto s = wallScene();
  s.goal = g2;
  KauthamPlanner cold(s);
  ASSERT_EQ(cold.solve(), PlanStatus::Solved);
  ASSERT_EQ(warm.potentials().size(), cold.potentials().size());
  for (std::size_t i = 0; i < cold.potentials().size(); ++i) {
    const double a = cold.potentials()[i], b = warm.potentials()[i];
    if (std::isinf(a)) EXPECT_TRUE(std::isinf(b));
    else EXPECT_NEAR(a, b, 1e-9 * (1 + a)) << i;
  }
  EXPECT_EQ(warm.channel(), cold.channel());
  expectValidChannel(warm);
}

TEST(Planner, ObstacleMoveRebuildsOnlyNearItAndEqualsAColdPlan) {
  KauthamPlanner warm(wallScene());
  ASSERT_EQ(warm.solve(), PlanStatus::Solved);
  const auto coldChecks = warm.stats().collision_checks;
  Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();
  moved.translation() = Eigen::Vector3d(0.45, 0.0, 0);  // the post from x = 0.3 to 0.75
  ASSERT_EQ(warm.moveObstacle(1, moved), PlanStatus::Solved) << warm.message();
  EXPECT_GT(warm.stats().cells_reused, 0u);
  EXPECT_LT(warm.stats().collision_checks, coldChecks);

  auto s = wallScene();
  s.obstacles[1].pose = moved;
  KauthamPlanner cold(s);
  ASSERT_EQ(cold.solve(), PlanStatus::Solved);
  const auto& a = warm.decomposition();
  const auto& b = cold.decomposition();
  ASSERT_EQ(a.leafCount(), b.leafCount());
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(a.leafCount()); ++i) {
    ASSERT_TRUE(a.centre(i).isApprox(b.centre(i))) << i;
    EXPECT_EQ(a.transparency(i), b.transparency(i)) << i;
  }
  EXPECT_EQ(warm.channel(), cold.channel());
  expectValidChannel(warm);
}

TEST(Planner, ThreeDimensionalScene) {
  const auto s = ariadne::parseScene(
      "<scene name='h3' dim='3'><bounds min='0 0 0' max='1 1 1'/>"
      "<robot name='r'><sphere radius='0.05'/></robot>"
      "<obstacle name='l'><box size='0.4 1 0.04' xyz='0.2 0.5 0.5'/></obstacle>"
      "<obstacle name='r'><box size='0.4 1 0.04' xyz='0.8 0.5 0.5'/></obstacle>"
      "<query init='0.2 0.2 0.2' goal='0.8 0.8 0.8'/><planner max-depth='5'/></scene>",
      "h3.xml");
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  expectValidChannel(p);
  bool crossed = false;  // through the slot between x = 0.4 and 0.6
  for (auto c : p.channel())
    crossed |= std::fabs(p.cell(c).centre.z() - 0.5) < 0.04 && std::fabs(p.cell(c).centre.x() - 0.5) < 0.1;
  EXPECT_TRUE(crossed);
}

TEST(Planner, TimeoutIsReported) {
  KauthamPlanner p(wallScene(false, 9));
  EXPECT_EQ(p.solve(Termination::after(std::chrono::seconds(0))), PlanStatus::Timeout);
}

// Seeded trials must see the same method-1 path on every run: OMPL's own PRM grows its roadmap
// on a second thread for as long as its time allows, and drew from the process's sequence of seeds.
TEST(Planner, TheSeededPathIsTheSameOnEveryRunWhateverRanBefore) {
  using namespace ariadne;
  using namespace ariadne::planner;
  const Scene s = parseScene(R"(<scene name='gap' dim='2'><bounds min='0 0' max='1 1' z='0'/>
    <robot><cylinder radius='0.03' length='0.02'/></robot>
    <obstacle><box size='0.1 0.8 0.05' xyz='0.5 0.4 0'/></obstacle>
    <query init='0.1 0.1' goal='0.9 0.1'/><planner max-depth='6'/></scene>)",
                             "gap");
  RoadmapPlanner first(s, RoadmapKind::Prm, 0, 3);
  const RoadmapResult a = first.solveSeeded(s.init, s.goal, 10.0);
  ASSERT_TRUE(a.solved);
  const auto simplified = first.simplify(a.path);
  // Between the two: OMPL's timed, threaded PRM, which draws from the process-wide seeds.
  RoadmapPlanner stock(s, RoadmapKind::Prm);
  ASSERT_TRUE(stock.solve(s.init, s.goal, 0.2).solved);
  const RoadmapResult again = first.solveSeeded(s.init, s.goal, 10.0);
  RoadmapPlanner other(s, RoadmapKind::Prm, 0, 3);
  const RoadmapResult b = other.solveSeeded(s.init, s.goal, 10.0);
  EXPECT_EQ(again.path, a.path);
  EXPECT_EQ(b.path, a.path);
  EXPECT_EQ(other.simplify(b.path), simplified);
  EXPECT_EQ(clearSolutionPath(s, s.init, s.goal, 0.5, 10.0, 0.05, 3),
            clearSolutionPath(s, s.init, s.goal, 0.5, 10.0, 0.05, 3));
  RoadmapPlanner seed4(s, RoadmapKind::Prm, 0, 4);
  EXPECT_NE(seed4.solveSeeded(s.init, s.goal, 10.0).path, a.path) << "the seed changes nothing";
  RoadmapPlanner rrt(s, RoadmapKind::RrtConnect);
  EXPECT_THROW(rrt.solveSeeded(s.init, s.goal, 1.0), std::logic_error);
}

// Method 1's path through a slot 2 mm wider than the robot: the wanted clearance (half a robot
// radius, 5 mm) closes the slot to the grown robot, and the next rung, 0.45 of the channel's
// narrowest cell, keeps the path off the slot's walls instead of grazing them.
TEST(Planner, ThePathThroughASlotNarrowerThanTheWantedClearanceKeepsWhatTheSlotAllows) {
  using namespace ariadne;
  using namespace ariadne::planner;
  const Scene s = parseScene(R"(<scene name='slot' dim='2'><bounds min='0 0' max='0.1 0.1' z='0'/>
    <robot><cylinder radius='0.01' length='0.02'/></robot>
    <obstacle><box size='0.01 0.039 0.05' xyz='0.05 0.0195 0'/></obstacle>
    <obstacle><box size='0.01 0.039 0.05' xyz='0.05 0.0805 0'/></obstacle>
    <query init='0.015 0.02' goal='0.085 0.08'/><planner max-depth='7'/></scene>)",
                             "slot");
  KauthamPlanner P(s);
  ASSERT_EQ(P.solve(), PlanStatus::Solved) << P.message();
  const double narrowest = narrowestChannelCell(P);
  ASSERT_LE(narrowest, 0.002);
  const auto path = clearSolutionPath(s, s.init, s.goal, 0.5, 4.0, narrowest);
  ASSERT_GE(path.size(), 2u);
  CollisionChecker checker(s);
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k + 1 < path.size(); ++k)
    for (int i = 0; i <= 200; ++i)
      least = std::min(least, checker.clearance(path[k] + (path[k + 1] - path[k]) * (i / 200.0)));
  EXPECT_GE(least, 0.3 * narrowest) << "the path grazes the slot (narrowest cell " << narrowest << " m)";
}
