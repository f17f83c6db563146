// Refinement guided by the harmonic function (<planner refine="channel">, docs/planner.md): a
// coarse tree, then the channel's undecided cells split a level a round. On every shipped scene
// and on generated ones the channel is as sound as the full build's (passable, decided cells,
// centres free by exact geometry, no stall) and no longer than 1.1 times it; a deep 3-D tree
// costs little more than a shallow one; a moved goal is refined again.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ariadne/planner/planner.h"
#include "test_support.h"

using namespace ariadne;
using ariadne::planner::KauthamPlanner;
using ariadne::planner::PlanStatus;

namespace {

const std::string kScenes = ARIADNE_SCENE_DIR;

double channelLength(const KauthamPlanner& p) {
  double L = 0;
  const auto& ch = p.channel();
  for (std::size_t k = 1; k < ch.size(); ++k) L += (p.cell(ch[k]).centre - p.cell(ch[k - 1]).centre).norm();
  return L;
}

// Plans s both ways; the refined channel is checked against the full build's.
void expectAsSound(Scene s, const std::string& what) {
  SCOPED_TRACE(what);
  s.planner.refine = Refinement::Full;
  KauthamPlanner full(s);
  const PlanStatus fs = full.solve();
  s.planner.refine = Refinement::Channel;
  KauthamPlanner refined(s);
  const PlanStatus rs = refined.solve();
  ASSERT_EQ(rs, fs) << refined.message();
  if (fs != PlanStatus::Solved) return;
  EXPECT_EQ(refined.stats().stalled_cells, 0u);
  EXPECT_LE(refined.stats().cells, full.stats().cells);
  CollisionChecker exact(s);
  for (const std::int32_t c : refined.channel()) {
    EXPECT_TRUE(refined.passable(c));
    EXPECT_FALSE(refined.decomposition().leafNode(c).capped) << "channel cell " << c << " is undecided";
    EXPECT_FALSE(exact.inCollision(refined.cell(c).centre)) << "channel cell " << c << "'s centre collides";
  }
  EXPECT_LE(channelLength(refined), 1.1 * channelLength(full));
  // Every capped cell is out of the model's passable set.
  for (std::size_t l = 0; l < refined.decomposition().leafCount(); ++l) {
    if (refined.decomposition().leafNode(std::int32_t(l)).capped) {
      EXPECT_FALSE(refined.passable(std::int32_t(l)));
    }
  }
}

}  // namespace

TEST(Refinement, OnEveryShippedSceneTheChannelIsAsSoundAndNoLongerThanTheFullBuilds) {
  for (const std::string name : {"maze2d", "corridor2d", "narrow2d", "serpentine2d", "hole3d", "blocked2d"})
    expectAsSound(loadScene(kScenes + "/" + name + ".xml"), name);
}

// Generated serpentines (lanes, wall thickness and robot drawn from a seed that is printed).
TEST(Refinement, OnGeneratedScenesTheChannelIsAsSound) {
  std::mt19937 rng(20261222);
  for (int k = 0; k < 6; ++k) {
    const int walls = std::uniform_int_distribution<int>(2, 9)(rng);
    const int depth = std::uniform_int_distribution<int>(6, 8)(rng);
    const double radius = std::uniform_real_distribution<double>(0.004, 0.02)(rng);
    const std::string xml = test::serpentineScene(walls, depth, radius);
    expectAsSound(parseScene(xml, "generated.xml"), "walls " + std::to_string(walls) + ", max-depth " +
                                                        std::to_string(depth) + ", robot radius " +
                                                        std::to_string(radius));
  }
}

// hole3d from max-depth 6 to 8: the full build's cells grow fifteen-fold; refined along the
// channel, each level costs at most twice the cells of the one before.
TEST(Refinement, ADeepThreeDimensionalTreeCostsLittleMoreThanAShallowOne) {
  Scene s = loadScene(kScenes + "/hole3d.xml");
  s.planner.refine = Refinement::Channel;
  std::size_t before = 0;
  for (int depth = 6; depth <= 8; ++depth) {
    s.planner.max_depth = depth;
    KauthamPlanner p(s);
    ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
    const std::size_t cells = p.stats().cells;
    if (before > 0) {
      EXPECT_LE(cells, 2 * before) << "max-depth " << depth;
    }
    EXPECT_LT(cells, 20000u) << "max-depth " << depth;
    before = cells;
  }
}

// A warm goal move refines again where the new channel runs (the new goal: halfway along the
// full build's channel).
TEST(Refinement, AMovedGoalIsRefinedAgainWhereTheNewChannelRuns) {
  Scene s = loadScene(kScenes + "/maze2d.xml");
  KauthamPlanner full(s);
  ASSERT_EQ(full.solve(), PlanStatus::Solved) << full.message();
  const Eigen::Vector3d goal = full.cell(full.channel()[full.channel().size() / 2]).centre;
  s.planner.refine = Refinement::Channel;
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  const std::size_t before = p.stats().cells;
  ASSERT_EQ(p.setGoal(goal), PlanStatus::Solved) << p.message();
  EXPECT_TRUE(p.cell(p.channel().back()).contains(goal, s.dim));
  for (const std::int32_t c : p.channel()) EXPECT_FALSE(p.decomposition().leafNode(c).capped);
  EXPECT_GE(p.stats().cells, before);  // what was refined stays
}

// A refinement cut short by max-cells leaves the tree it had, and the next query plans afresh
// (here to the same limit) instead of reading a tree without its graph.
TEST(Refinement, ARefinementCutShortLeavesAPlannerThatPlansAfresh) {
  Scene s = loadScene(kScenes + "/maze2d.xml");
  s.planner.refine = Refinement::Channel;
  s.planner.max_cells = 1500;  // the coarse tree fits, the refined one does not
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::TooManyCells) << p.message();
  EXPECT_NE(p.message().find("while refining the channel"), std::string::npos) << p.message();
  EXPECT_EQ(p.setGoal(s.goal), PlanStatus::TooManyCells) << p.message();
  EXPECT_EQ(p.setInit(s.init), PlanStatus::TooManyCells) << p.message();
}
