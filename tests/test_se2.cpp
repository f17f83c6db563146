// Planning in SE2 (space="SE2": x, y and the heading θ, periodic; docs/scenes.md): the scene
// format, collision at turned poses against an independent separating-axis test, the cell reach
// that counts the turn, neighbours across ±π against brute force, no stall on a long corridor,
// the bar of doorway_se2 turning to pass, and OMPL on SE2StateSpace with the same checker (the
// command lines: test_plan_cli).
#include <gtest/gtest.h>

#include <cmath>
#include <iomanip>
#include <random>
#include <set>

#include "ariadne/common/error.h"
#include "ariadne/planner/harmonic.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/roadmap.h"
#include "test_support.h"

using namespace ariadne;
using ariadne::planner::Decomposition;
using ariadne::planner::KauthamPlanner;
using ariadne::planner::PlanStatus;
using ariadne::planner::Termination;

namespace {

const std::string kScenes = ARIADNE_SCENE_DIR;

// A rectangle in the plane: centre, half sides, heading.
struct Rect {
  Eigen::Vector2d c;
  double hx, hy, angle;
};

// The separating axis test of two rectangles, written apart from the checker; touching meets.
bool meet(const Rect& a, const Rect& b) {
  const Eigen::Vector2d ua(std::cos(a.angle), std::sin(a.angle)), va(-ua.y(), ua.x());
  const Eigen::Vector2d ub(std::cos(b.angle), std::sin(b.angle)), vb(-ub.y(), ub.x());
  const Eigen::Vector2d d = a.c - b.c;
  for (const Eigen::Vector2d& n : {ua, va, ub, vb}) {
    const double ra = a.hx * std::fabs(n.dot(ua)) + a.hy * std::fabs(n.dot(va));
    const double rb = b.hx * std::fabs(n.dot(ub)) + b.hy * std::fabs(n.dot(vb));
    if (std::fabs(n.dot(d)) > ra + rb) return false;
  }
  return true;
}

// A bar (box robot, length along its x) and box walls standing through its height.
struct Walls {
  double bar_length, bar_width;
  std::vector<Rect> boxes;

  Rect barAt(const Eigen::Vector3d& q) const { return {q.head<2>(), bar_length / 2, bar_width / 2, q.z()}; }
  bool hits(const Eigen::Vector3d& q) const {
    for (const Rect& b : boxes)
      if (meet(barAt(q), b)) return true;
    return false;
  }
  std::string xml(const std::string& name, const Eigen::Vector3d& init, const Eigen::Vector3d& goal,
                  const std::string& planner) const {
    std::ostringstream o;
    o << std::setprecision(17) << "<scene name='" << name << "' space='SE2'><bounds min='0 0' max='1 1' z='0'/>"
      << "<robot name='bar'><box size='" << bar_length << " " << bar_width << " " << bar_width << "'/></robot>";
    int k = 0;
    for (const Rect& b : boxes)
      o << "<obstacle name='w" << k++ << "'><box size='" << 2 * b.hx << " " << 2 * b.hy << " 0.2' xyz='" << b.c.x()
        << " " << b.c.y() << " 0' rpy='0 0 " << b.angle << "'/></obstacle>";
    o << "<query init='" << init.x() << " " << init.y() << " " << init.z() << "' goal='" << goal.x() << " " << goal.y()
      << " " << goal.z() << "'/>" << planner << "</scene>";
    return o.str();
  }
};

// doorway_se2's geometry (scripts/gen_scenes.py).
Walls doorway() { return {0.3, 0.04, {{{0.5, 0.12}, 0.04, 0.32, 0.0}, {{0.5, 0.88}, 0.04, 0.32, 0.0}}}; }

// Walls across the unit square, gaps at alternating ends: a corridor `walls + 1` lanes long.
Walls serpentine(int walls) {
  Walls w{0.06, 0.015, {}};
  for (int k = 0; k < walls; ++k) {
    const double y = (k + 1.0) / (walls + 1);
    const double gap = 0.12;              // the gap: the bar turns into the next lane through it
    const double half = (1.2 - gap) / 2;  // from past one side of the bounds to the gap at the other
    w.boxes.push_back(k % 2 ? Rect{{gap + half, y}, half, 0.01, 0.0} : Rect{{1 - gap - half, y}, half, 0.01, 0.0});
  }
  return w;
}

}  // namespace

TEST(Se2Scene, ParsesTheHeadingAndWrapsIt) {
  const Scene s = parseScene(doorway().xml("d", {0.25, 0.5, 1.5 + 2 * kPi}, {0.75, 0.5, -4.0}, ""), "d.xml");
  EXPECT_EQ(s.topology(), Space::SE2);
  EXPECT_EQ(s.dim, 3);
  EXPECT_EQ(s.translations(), 2);
  EXPECT_TRUE(s.planar());
  EXPECT_EQ(s.periodicAxis(), 2);
  EXPECT_DOUBLE_EQ(s.lo.z(), -kPi);
  EXPECT_DOUBLE_EQ(s.hi.z(), kPi);
  EXPECT_NEAR(s.init.z(), 1.5, 1e-12);
  EXPECT_NEAR(s.goal.z(), 2 * kPi - 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(robotSwing(s), std::hypot(0.15, 0.02));
  // dim alone keeps meaning what it did.
  const Scene r2 = parseScene(
      "<scene name='r' dim='2'><bounds min='0 0' max='1 1' z='0.3'/><robot><sphere radius='0.1'/></robot>"
      "<query init='0.2 0.2' goal='0.8 0.8'/></scene>",
      "r.xml");
  EXPECT_EQ(r2.topology(), Space::R2);
  EXPECT_DOUBLE_EQ(r2.planeZ(), 0.3);
  EXPECT_DOUBLE_EQ(robotSwing(r2), 0.0);
}

TEST(Se2Scene, RefusesWhatDoesNotFitTheSpace) {
  const std::string robot = "<robot><box size='0.2 0.02 0.02'/></robot>";
  const struct {
    std::string xml, expect;
  } cases[] = {
      {"<scene name='x' space='SO3'><bounds min='0 0' max='1 1'/>" + robot +
           "<query init='.1 .1 0' goal='.9 .9 0'/></scene>",
       "unknown space 'SO3'"},
      {"<scene name='x' space='SE2' dim='3'><bounds min='0 0' max='1 1'/>" + robot +
           "<query init='.1 .1 0' goal='.9 .9 0'/></scene>",
       "does not fit space"},
      {"<scene name='x'><bounds min='0 0' max='1 1'/>" + robot + "<query init='.1 .1' goal='.9 .9'/></scene>",
       "missing attribute 'dim'"},
      {"<scene name='x' space='SE2'><bounds min='0 0 -3' max='1 1 3'/>" + robot +
           "<query init='.1 .1 0' goal='.9 .9 0'/></scene>",
       "expected 2 numbers"},
      {"<scene name='x' space='SE2'><bounds min='0 0' max='1 1'/>" + robot +
           "<query init='.1 .1' goal='.9 .9'/></scene>",
       "'init': expected 3 numbers"},
  };
  for (const auto& c : cases) test::expectSceneRefused(c.xml, c.expect, "x.xml:1");
}

TEST(Se2Collision, TurnedPosesMatchTheSeparatingAxisTest) {
  Walls w = doorway();
  w.boxes.push_back({{0.2, 0.8}, 0.05, 0.1, 0.6});  // a turned wall too
  const Scene s = parseScene(w.xml("c", {0.25, 0.5, 0}, {0.75, 0.5, 0}, ""), "c.xml");
  CollisionChecker checker(s);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0), t(-4.0, 4.0);
  int hits = 0;
  for (int k = 0; k < 4000; ++k) {
    const double th = t(rng), y = u(rng), x = u(rng);  // last coordinate first: test_support.h, draw order
    const Eigen::Vector3d q(x, y, th);
    const bool expected = w.hits(q);
    hits += expected;
    ASSERT_EQ(checker.inCollision(q), expected) << "case " << k << ": q = " << q.transpose();
    if (!expected) {
      ASSERT_GT(checker.clearance(q), 0.0) << "case " << k << ": q = " << q.transpose();
    }
  }
  EXPECT_GT(hits, 400);
  EXPECT_LT(hits, 3600);
}

TEST(Se2Collision, ClearancesAtTurnedPosesAreTheHandComputedOnes) {
  // One wall face at x = 0.4, the bar's centre at x = 0.2: the bar reaches 0.15 cos θ + 0.02 sin θ.
  const Walls w{0.3, 0.04, {{{0.6, 0.5}, 0.2, 0.4, 0.0}}};
  const Scene s = parseScene(w.xml("h", {0.2, 0.5, 0}, {0.2, 0.5, 0}, ""), "h.xml");
  CollisionChecker checker(s);
  EXPECT_NEAR(checker.clearance({0.2, 0.5, kPi / 2}), 0.2 - 0.02, 1e-9);
  EXPECT_NEAR(checker.clearance({0.2, 0.5, -kPi / 2}), 0.2 - 0.02, 1e-9);
  const double c45 = std::cos(kPi / 4);
  EXPECT_NEAR(checker.clearance({0.2, 0.5, kPi / 4}), 0.2 - 0.15 * c45 - 0.02 * c45, 1e-9);
  EXPECT_NEAR(checker.clearance({0.2, 0.5, 0.0}), 0.2 - 0.15, 1e-9);
  EXPECT_FALSE(checker.inCollision({0.2, 0.5, 0.0}));
  EXPECT_TRUE(checker.inCollision({0.26, 0.5, 0.0}));           // 0.41 > 0.4
  EXPECT_FALSE(checker.inCollision({0.26, 0.5, kPi / 2}));      // turned, it fits
  EXPECT_TRUE(checker.inCollision({0.26, 0.5, kPi + 0.01}));    // θ and θ + π: the same bar
  EXPECT_FALSE(checker.inCollision({0.26, 0.5, 5 * kPi / 2}));  // wraps
}

// A Clear answer certifies every configuration whose motion from q moves no robot point as far
// as the radius: translations t and turns α with |t| + swing·|α| below it.
TEST(Se2Collision, AClearCertificateHoldsForEveryTurnWithinTheReach) {
  const Walls w = serpentine(3);
  const Scene s = parseScene(w.xml("p", {0.1, 0.1, 0}, {0.9, 0.9, 0}, ""), "p.xml");
  CollisionChecker checker(s);
  const double swing = robotSwing(s);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0), t(-kPi, kPi), r(0.005, 0.1);
  int clear = 0;
  for (int k = 0; k < 1500; ++k) {
    const double th = t(rng), y = u(rng), x = u(rng);  // last coordinate first: test_support.h, draw order
    const Eigen::Vector3d q(x, y, th);
    const double radius = r(rng);
    if (checker.proximity(q, radius) != CollisionChecker::Proximity::Clear) continue;
    ++clear;
    for (int m = 0; m < 20; ++m) {
      const double share = u(rng);  // of the radius spent on the turn
      const double alpha = (u(rng) < 0.5 ? -1 : 1) * share * 0.999 * radius / swing;
      const double dir = t(rng), len = (1 - share) * 0.999 * radius * u(rng);
      const Eigen::Vector3d p = q + Eigen::Vector3d(len * std::cos(dir), len * std::sin(dir), alpha);
      ASSERT_FALSE(w.hits(p)) << "case " << k << ": q = " << q.transpose() << ", radius " << radius
                              << ", p = " << p.transpose();
    }
  }
  EXPECT_GT(clear, 200);
}

// Brute force over all pairs, the heading's cells at -π and π touching: the leaves sharing a face.
TEST(Se2Decomposition, NeighboursWrapAcrossTheTurnAsBruteForceSays) {
  const Scene s = parseScene(doorway().xml("n", {0.25, 0.5, 1.5}, {0.75, 0.5, 1.5}, "<planner max-depth='4'/>"),
                             "n.xml");
  CollisionChecker checker(s);
  Decomposition d(s);
  ASSERT_EQ(d.build(checker, Termination::never()), PlanStatus::Solved);
  const auto L = static_cast<std::int32_t>(d.leafCount());
  ASSERT_GT(L, 200);
  int across = 0;
  for (std::int32_t i = 0; i < L; ++i) {
    const std::set<std::int32_t> listed(d.neighbours(i).begin(), d.neighbours(i).end());
    const Eigen::Vector3d ci = d.centre(i), si = d.size(i);
    for (std::int32_t j = 0; j < L; ++j) {
      if (j == i) continue;
      const Eigen::Vector3d cj = d.centre(j), sj = d.size(j);
      bool share = false, wraps = false;
      for (const double shift : {0.0, -2 * kPi, 2 * kPi}) {
        int touching = 0, overlapping = 0;
        for (int a = 0; a < 3; ++a) {
          const double gap = std::fabs(ci[a] - cj[a] - (a == 2 ? shift : 0.0)) - 0.5 * (si[a] + sj[a]);
          if (std::fabs(gap) < 1e-9) ++touching;
          else if (gap < 0) ++overlapping;
        }
        if (touching == 1 && overlapping == 2) {
          share = true;
          wraps = wraps || shift != 0.0;
        }
      }
      ASSERT_EQ(share, listed.count(j) == 1)
          << "leaves " << i << " at " << ci.transpose() << " and " << j << " at " << cj.transpose();
      across += wraps;
    }
    // The heading has no border: only the x,y sides of the bounds count.
    const bool onXyBorder = std::fabs(ci.x() - 0.5 * si.x()) < 1e-12 || std::fabs(ci.x() + 0.5 * si.x() - 1) < 1e-12 ||
                            std::fabs(ci.y() - 0.5 * si.y()) < 1e-12 || std::fabs(ci.y() + 0.5 * si.y() - 1) < 1e-12;
    if (!onXyBorder) {
      EXPECT_EQ(d.borderConductance(i), 0.0) << "leaf " << i << " at " << ci.transpose();
    }
    // A heading off by whole turns finds the same leaf.
    EXPECT_EQ(d.locate(ci + Eigen::Vector3d(0, 0, 2 * kPi)), i);
    EXPECT_EQ(d.locate(ci - Eigen::Vector3d(0, 0, 4 * kPi)), i);
  }
  EXPECT_GT(across, 50);
}

// A cell proven free is free at every x, y and heading in it, the turn's sweep counted; one proven
// forbidden is forbidden throughout.
TEST(Se2Decomposition, CertifiedCellsHoldAtEveryHeadingInThem) {
  const Walls w = doorway();
  const Scene s = parseScene(
      w.xml("z", {0.25, 0.5, 1.5}, {0.75, 0.5, 1.5}, "<planner max-depth='6' obstacle-depth='6'/>"), "z.xml");
  CollisionChecker checker(s);
  Decomposition d(s);
  ASSERT_EQ(d.build(checker, Termination::never()), PlanStatus::Solved);
  int certified = 0, blocked = 0;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(d.leafCount()); ++i) {
    const auto& n = d.leafNode(i);
    if (!n.certified && !n.blocked) continue;
    (n.certified ? certified : blocked)++;
    const Eigen::Vector3d c = d.centre(i), sz = d.size(i);
    for (int k = 0; k < 125; ++k) {
      const int ix = k % 5, iy = (k - ix) % 25 / 5, it = (k - ix - 5 * iy) / 25;  // a 5×5×5 grid, corners too
      const Eigen::Vector3d f(ix * 0.25 - 0.5, iy * 0.25 - 0.5, it * 0.25 - 0.5);
      const Eigen::Vector3d q = c + f.cwiseProduct(sz);
      ASSERT_EQ(w.hits(q), n.blocked) << "leaf " << i << " (" << (n.blocked ? "blocked" : "certified") << ") at "
                                      << c.transpose() << ", size " << sz.transpose() << ": q = " << q.transpose();
    }
  }
  EXPECT_GT(certified, 50);
  EXPECT_GT(blocked, 20);
}

TEST(Se2Planner, TheBarTurnsToPassTheDoorwayAndBack) {
  const Scene s = loadScene(kScenes + "/doorway_se2.xml");
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  EXPECT_EQ(p.stats().stalled_cells, 0u);
  const Walls w = doorway();
  bool inDoor = false;
  for (const std::int32_t c : p.channel()) {
    const auto cell = p.cell(c);
    EXPECT_TRUE(p.passable(c));
    EXPECT_FALSE(w.hits(cell.centre)) << "channel cell " << c << " at " << cell.centre.transpose();
    if (std::fabs(cell.centre.x() - 0.5) < 0.04) {
      inDoor = true;
      const double off = std::fabs(wrapAngle(cell.centre.z()));
      EXPECT_LT(std::min(off, kPi - off), 0.75) << "a channel cell in the doorway at " << cell.centre.transpose();
    }
  }
  EXPECT_TRUE(inDoor);
  const auto first = p.cell(p.channel().front()), last = p.cell(p.channel().back());
  EXPECT_TRUE(first.contains(s.init, 3));
  EXPECT_TRUE(last.contains(s.goal, 3));
  // At init's heading the bar does not fit the doorway (scripts/gen_scenes.py checks that no
  // path keeps it).
  EXPECT_TRUE(w.hits({0.5, 0.5, s.init.z()}));
}

TEST(Se2Planner, ALongCorridorHasNoStallAndASoundChannel) {
  const Walls w = serpentine(6);
  const Scene s = parseScene(w.xml("long", {0.9, 0.07, 0}, {0.1, 0.93, kPi}, "<planner max-depth='6'/>"), "l.xml");
  for (const Refinement r : {Refinement::Channel, Refinement::Full}) {
    Scene t = s;
    t.planner.refine = r;
    KauthamPlanner p(t);
    ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
    EXPECT_EQ(p.stats().stalled_cells, 0u);
    for (const std::int32_t c : p.channel()) {
      EXPECT_TRUE(p.passable(c));
      EXPECT_FALSE(w.hits(p.cell(c).centre)) << "channel cell at " << p.cell(c).centre.transpose();
    }
    // Down the potential to the goal: every lane is walked (7 lanes, each about 0.8 m).
    double length = 0;
    for (std::size_t k = 1; k < p.channel().size(); ++k)
      length += p.decomposition().distance(p.cell(p.channel()[k]).centre, p.cell(p.channel()[k - 1]).centre);
    EXPECT_GT(length, 5.0);
  }
}

// Refined along the channel (the default: three axes), the channel is as sound as the full
// build's and no longer than 1.1 times it, measured by the farthest point's arc.
TEST(Se2Planner, RefinedAlongTheChannelIsAsSoundAsTheFullBuild) {
  const Walls door = doorway(), lanes = serpentine(4);
  const struct {
    Scene scene;
    const Walls* walls;
  } cases[] = {
      {parseScene(door.xml("d6", {0.25, 0.5, kPi / 2}, {0.75, 0.5, kPi / 2}, "<planner max-depth='6'/>"), "d6.xml"),
       &door},
      {parseScene(lanes.xml("s6", {0.9, 0.1, 0}, {0.1, 0.9, kPi}, "<planner max-depth='6'/>"), "s6.xml"), &lanes},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.scene.name);
    double length[2] = {0, 0};
    for (const Refinement r : {Refinement::Full, Refinement::Channel}) {
      Scene t = c.scene;
      t.planner.refine = r;
      KauthamPlanner p(t);
      ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
      EXPECT_EQ(p.stats().stalled_cells, 0u);
      for (std::size_t k = 0; k < p.channel().size(); ++k) {
        const std::int32_t ch = p.channel()[k];
        EXPECT_TRUE(p.passable(ch));
        EXPECT_FALSE(p.undecided(ch));
        EXPECT_FALSE(c.walls->hits(p.cell(ch).centre)) << p.cell(ch).centre.transpose();
        if (k > 0)
          length[r == Refinement::Channel] += p.decomposition().distance(p.cell(ch).centre,
                                                                         p.cell(p.channel()[k - 1]).centre);
      }
    }
    EXPECT_LE(length[1], 1.1 * length[0]) << "refined " << length[1] << " against the full build's " << length[0];
  }
}

TEST(Se2Planner, AGoalOffByWholeTurnsIsTheSameGoal) {
  const Scene s = loadScene(kScenes + "/doorway_se2.xml");
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved);
  const auto channel = p.channel();
  ASSERT_EQ(p.setGoal(s.goal + Eigen::Vector3d(0, 0, 4 * kPi)), PlanStatus::Solved);
  EXPECT_NEAR(p.goal().z(), s.goal.z(), 1e-12);
  EXPECT_EQ(p.channel(), channel);
}

TEST(Se2Roadmap, OmplPlansTheDoorwayOnSe2StateSpaceWithTheSameChecker) {
  const Scene s = loadScene(kScenes + "/doorway_se2.xml");
  const Walls w = doorway();
  for (const auto kind : {planner::RoadmapKind::RrtConnect, planner::RoadmapKind::Prm}) {
    planner::RoadmapPlanner rm(s, kind);
    const auto r = rm.solve(s.init, s.goal, 10.0);
    ASSERT_TRUE(r.solved);
    ASSERT_GE(r.path.size(), 2u);
    EXPECT_NEAR(r.path.front().z(), s.init.z(), 1e-9);
    for (const auto& q : r.path) EXPECT_FALSE(w.hits(q)) << q.transpose();
  }
}
