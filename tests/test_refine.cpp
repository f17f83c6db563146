// Refinement along the channel (<planner refine="channel">, the default in 3-D; docs/planner.md):
// a coarse tree, then the undecided cells of the shortest route split, round by round. On every
// shipped scene and on generated ones the channel is as sound as the full build's (passable,
// decided cells, centres free by exact geometry, no stall) and no longer than 1.1 times it; a deep
// 3-D tree costs little more than a shallow one; a moved goal is refined again; a user who left
// the refined corridor is led on from where they are after a refinement on request.
#include <gtest/gtest.h>

#include <chrono>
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

// Generated 3-D scenes: plates with a hole each, at places drawn from a seed that is printed
// (seed 4 is the one whose channel ran 1.103 times the full build's before the channel's
// undecided neighbours were refined too).
TEST(Refinement, OnGeneratedThreeDimensionalScenesTheChannelIsAsSound) {
  for (const unsigned seed : {2u, 4u, 6u, 8u}) {
    const int plates = int(seed % 3) + 1;
    const double radius = 0.02 + 0.01 * (seed % 4);
    expectAsSound(parseScene(test::platesScene(seed, plates, 6, radius, 2.0), "plates.xml"),
                  "seed " + std::to_string(seed) + ", " + std::to_string(plates) + " plates, robot radius " +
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

namespace {

// Up to `n` centres of undecided cells, spread over the leaf ids, that the full build leads on
// from: where a user may stand outside the refined corridor.
std::vector<Eigen::Vector3d> undecidedPlaces(KauthamPlanner& p, const KauthamPlanner& full, std::size_t n) {
  std::vector<Eigen::Vector3d> all;
  for (std::size_t l = 0; l < p.decomposition().leafCount(); ++l) {
    const auto leaf = static_cast<std::int32_t>(l);
    if (!p.undecided(leaf)) continue;
    const std::int32_t there = full.decomposition().locate(p.cell(leaf).centre);
    if (full.passable(there) && !full.localChannel(there).empty() && !p.checker().inCollision(p.cell(leaf).centre))
      all.push_back(p.cell(leaf).centre);
  }
  std::vector<Eigen::Vector3d> out;
  for (std::size_t k = 0; k < n && !all.empty(); ++k) out.push_back(all[k * all.size() / n]);
  return out;
}

// From q the model leads to the goal through decided, passable cells, with no stall.
void expectLedFrom(const KauthamPlanner& p, const Eigen::Vector3d& q) {
  const std::int32_t at = p.decomposition().locate(q);
  ASSERT_GE(at, 0);
  EXPECT_FALSE(p.undecided(at));
  EXPECT_TRUE(p.passable(at));
  const auto way = p.localChannel(at);
  ASSERT_FALSE(way.empty()) << "no local channel from the refined place";
  EXPECT_EQ(way.back(), p.goalCell());
  for (const std::int32_t c : way) {
    EXPECT_TRUE(p.passable(c));
    EXPECT_FALSE(p.undecided(c));
  }
  std::vector<std::uint8_t> passable(p.decomposition().leafCount());
  for (std::size_t l = 0; l < passable.size(); ++l) passable[l] = p.passable(std::int32_t(l));
  EXPECT_EQ(planner::HarmonicFunction::stalledCells(p.decomposition(), passable, p.potentials(), p.goalCell()), 0u);
}

}  // namespace

// A user beside the refined corridor stands in an undecided cell, which the model reads as C_O.
// A refinement on request there splits the cells on the way from them to the goal: where the full
// build leads on, their cell is then decided and passable, and the model leads them on from it.
// The query's channel stays sound, and the cells refined for one place stay for the next.
TEST(Refinement, ARefinementOnRequestLeadsOnAUserWhoLeftTheCorridor) {
  for (const std::string name : {"hole3d", "maze2d", "serpentine2d"}) {
    SCOPED_TRACE(name);
    Scene s = loadScene(kScenes + "/" + name + ".xml");
    s.planner.refine = Refinement::Full;
    KauthamPlanner full(s);
    ASSERT_EQ(full.solve(), PlanStatus::Solved) << full.message();
    s.planner.refine = Refinement::Channel;
    KauthamPlanner p(s);
    ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
    const auto places = undecidedPlaces(p, full, 4);
    ASSERT_EQ(places.size(), 4u) << "too few undecided cells the full build leads on from";
    int asked = 0;
    for (const Eigen::Vector3d& q : places) {
      SCOPED_TRACE(testing::Message() << "at " << q.transpose());
      if (!p.undecided(p.decomposition().locate(q))) continue;  // refined for an earlier place
      ++asked;
      const std::size_t before = p.stats().cells;
      bool changed = false;
      ASSERT_EQ(p.refineAt(q, changed), PlanStatus::Solved) << p.message();
      EXPECT_TRUE(changed);
      EXPECT_GT(p.stats().cells, before);
      expectLedFrom(p, q);
      ASSERT_FALSE(p.channel().empty());
      for (const std::int32_t c : p.channel()) EXPECT_FALSE(p.undecided(c));
      // Asked again at the same place, nothing is left to split.
      ASSERT_EQ(p.refineAt(q, changed), PlanStatus::Solved);
      EXPECT_FALSE(changed);
    }
    EXPECT_GE(asked, 2);
  }
}

// A place in collision, out of bounds, or with the full build, changes nothing.
TEST(Refinement, ARefinementOnRequestWhereNoRobotCanBeChangesNothing) {
  Scene s = loadScene(kScenes + "/hole3d.xml");
  s.planner.refine = Refinement::Channel;
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  const std::size_t cells = p.stats().cells;
  bool changed = true;
  EXPECT_EQ(p.refineAt(Eigen::Vector3d(9, 9, 9), changed), PlanStatus::Solved);
  EXPECT_FALSE(changed);
  Eigen::Vector3d inside = Eigen::Vector3d::Zero();
  for (std::size_t l = 0; l < p.decomposition().leafCount(); ++l)
    if (p.cell(std::int32_t(l)).transparency == 0.0 && p.checker().inCollision(p.cell(std::int32_t(l)).centre)) {
      inside = p.cell(std::int32_t(l)).centre;
      break;
    }
  ASSERT_TRUE(p.checker().inCollision(inside));
  EXPECT_EQ(p.refineAt(inside, changed), PlanStatus::Solved);
  EXPECT_FALSE(changed);
  EXPECT_EQ(p.stats().cells, cells);
  s.planner.refine = Refinement::Full;
  KauthamPlanner full(s);
  ASSERT_EQ(full.solve(), PlanStatus::Solved);
  EXPECT_EQ(full.refineAt(s.init, changed), PlanStatus::Solved);
  EXPECT_FALSE(changed);
}

// A hostile client stands in one undecided cell after another. Requests take the tree to at most
// four times the cells the plan settled on (one request past that, no more), then change nothing.
TEST(Refinement, RequestsCannotGrowTheTreePastFourTimesThePlans) {
  Scene s = loadScene(kScenes + "/hole3d.xml");
  s.planner.max_depth = 7;  // the full build: 110,811 cells
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  const std::size_t settled = p.stats().cells;
  std::vector<Eigen::Vector3d> places;
  for (std::size_t l = 0; l < p.decomposition().leafCount(); ++l)
    if (p.undecided(std::int32_t(l)) && !p.checker().inCollision(p.cell(std::int32_t(l)).centre))
      places.push_back(p.cell(std::int32_t(l)).centre);
  std::size_t most = 0, refused = 0;
  for (const Eigen::Vector3d& q : places) {
    const std::size_t before = p.decomposition().leafCount();
    bool changed = false;
    ASSERT_EQ(p.refineAt(q, changed), PlanStatus::Solved) << p.message();
    if (before >= 4 * settled) {
      EXPECT_FALSE(changed) << "a request past the limit changed the tree";
      ++refused;
    }
    most = std::max(most, p.decomposition().leafCount());
  }
  EXPECT_GT(refused, 0u) << "the sweep never reached the limit: " << most << " cells from " << settled;
  EXPECT_LT(most, 5 * settled);
  EXPECT_EQ(p.potentials().size(), p.decomposition().leafCount());
}

// A refinement on request cut short by its budget keeps what it refined and solves it: the
// model fits the tree (a potential for every cell), with no stall, wherever it was cut (a
// condition that fires on its n-th asking, so the cuts fall in the same places on every machine).
TEST(Refinement, ARequestCutShortByItsBudgetLeavesAModelThatFitsTheTree) {
  Scene s = loadScene(kScenes + "/hole3d.xml");
  s.planner.max_depth = 8;
  s.planner.coarse_depth = 3;   // undecided cells five levels above max-depth, one level a round:
  s.planner.refine_levels = 1;  // a request takes rounds
  KauthamPlanner first(s);
  ASSERT_EQ(first.solve(), PlanStatus::Solved);
  const std::size_t before = first.decomposition().leafCount();
  // A place whose request takes two rounds or more: undecided cells with a free centre, the
  // largest first.
  std::vector<std::int32_t> leaves;
  for (std::size_t l = 0; l < before; ++l)
    if (first.undecided(std::int32_t(l)) && !first.checker().inCollision(first.cell(std::int32_t(l)).centre))
      leaves.push_back(std::int32_t(l));
  std::stable_sort(leaves.begin(), leaves.end(),
                   [&](std::int32_t a, std::int32_t b) { return first.cell(a).level < first.cell(b).level; });
  Eigen::Vector3d q = Eigen::Vector3d::Constant(NAN);
  std::size_t after = 0;
  bool changed = false;
  for (std::size_t k = 0; k < leaves.size() && k < 60 && std::isnan(q.x()); ++k) {
    KauthamPlanner p(s);
    ASSERT_EQ(p.solve(), PlanStatus::Solved);
    const Eigen::Vector3d at = first.cell(leaves[k]).centre;
    ASSERT_EQ(p.refineAt(at, changed), PlanStatus::Solved);
    if (p.stats().refine_rounds >= 2) {
      q = at;
      after = p.decomposition().leafCount();
    }
  }
  ASSERT_FALSE(std::isnan(q.x())) << "no request of two rounds among the first 60 places";
  int partial = 0;
  for (long n = 1; n <= 40; ++n) {
    SCOPED_TRACE(testing::Message() << "cut at the " << n << "th asking");
    KauthamPlanner p(s);
    ASSERT_EQ(p.solve(), PlanStatus::Solved);
    ASSERT_EQ(p.refineAt(q, changed, planner::Termination::afterAsked(n)), PlanStatus::Solved) << p.message();
    const std::size_t cells = p.decomposition().leafCount();
    partial += cells > before && cells < after;
    ASSERT_EQ(p.potentials().size(), cells);
    std::vector<std::uint8_t> passable(cells);
    for (std::size_t l = 0; l < cells; ++l) passable[l] = p.passable(std::int32_t(l));
    EXPECT_EQ(planner::HarmonicFunction::stalledCells(p.decomposition(), passable, p.potentials(), p.goalCell()), 0u);
    EXPECT_FALSE(p.channel().empty());
  }
  EXPECT_GT(partial, 0) << "no cut fell between the rounds";
}
