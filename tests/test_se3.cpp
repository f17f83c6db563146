// Planning SE3 objects by orientation slices (space="SE3"; docs/scenes.md, docs/planner.md): the
// query's orientations, collision at a slice's orientation against an independent separating
// axis test, peg_se3's peg passing its hole only upright, and a slice re-planned warm for another
// orientation that equals the cold plan there cell for cell (the command lines: test_plan_cli).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "ariadne/common/error.h"
#include "ariadne/planner/planner.h"
#include "test_support.h"

using namespace ariadne;
using ariadne::planner::KauthamPlanner;
using ariadne::planner::PlanStatus;

namespace {

const std::string kScenes = ARIADNE_SCENE_DIR;
const Eigen::Vector3d kUpright(0, 1.570796, 0);  // peg_se3's init and goal

// A box: centre, half sides, orientation.
struct Obb {
  Eigen::Vector3d c, h;
  Eigen::Matrix3d R;
};

// The separating axis test of two boxes (their 3 + 3 face normals and 9 edge crossings), written
// apart from the checker; touching meets.
bool meet(const Obb& a, const Obb& b) {
  std::vector<Eigen::Vector3d> axes;
  for (int i = 0; i < 3; ++i) {
    axes.push_back(a.R.col(i));
    axes.push_back(b.R.col(i));
    for (int j = 0; j < 3; ++j) axes.push_back(a.R.col(i).cross(b.R.col(j)));
  }
  const Eigen::Vector3d d = a.c - b.c;
  for (const Eigen::Vector3d& n : axes) {
    if (n.squaredNorm() < 1e-18) continue;  // parallel edges: the face normals decide
    double ra = 0, rb = 0;
    for (int i = 0; i < 3; ++i) {
      ra += a.h[i] * std::fabs(n.dot(a.R.col(i)));
      rb += b.h[i] * std::fabs(n.dot(b.R.col(i)));
    }
    if (std::fabs(n.dot(d)) > ra + rb + 1e-12 * n.norm()) return false;
  }
  return true;
}

// peg_se3's plate (scripts/gen_scenes.py) and its peg.
std::vector<Obb> plate() {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  return {{{0.125, 0.5, 0.5}, {0.325, 0.7, 0.04}, I},
          {{0.875, 0.5, 0.5}, {0.325, 0.7, 0.04}, I},
          {{0.5, 0.125, 0.5}, {0.05, 0.325, 0.04}, I},
          {{0.5, 0.875, 0.5}, {0.05, 0.325, 0.04}, I}};
}
bool pegHits(const Eigen::Vector3d& q, const Eigen::Vector3d& rpy) {
  const Obb peg{q, {0.15, 0.03, 0.03}, rpyRotation(rpy)};
  for (const Obb& b : plate())
    if (meet(peg, b)) return true;
  return false;
}

// Every leaf the same: geometry, class, potential.
void expectSameCells(const KauthamPlanner& a, const KauthamPlanner& b) {
  ASSERT_EQ(a.decomposition().leafCount(), b.decomposition().leafCount());
  for (std::int32_t l = 0; l < static_cast<std::int32_t>(a.decomposition().leafCount()); ++l) {
    const Cell ca = a.cell(l), cb = b.cell(l);
    ASSERT_EQ(ca.centre, cb.centre) << "leaf " << l;
    ASSERT_EQ(ca.size, cb.size) << "leaf " << l;
    ASSERT_EQ(ca.cls, cb.cls) << "leaf " << l << " at " << ca.centre.transpose();
    ASSERT_EQ(ca.transparency, cb.transparency) << "leaf " << l;
    if (std::isfinite(ca.potential) || std::isfinite(cb.potential)) {
      ASSERT_NEAR(ca.potential, cb.potential, 1e-9 * std::max(1.0, std::fabs(ca.potential))) << "leaf " << l;
    }
  }
  EXPECT_EQ(a.channel(), b.channel());
}

}  // namespace

TEST(Se3Scene, ReadsTheQuerysOrientationsAndRefusesWhatDoesNotFit) {
  const Scene s = loadScene(kScenes + "/peg_se3.xml");
  EXPECT_EQ(s.topology(), Space::SE3);
  EXPECT_EQ(s.dim, 3);
  EXPECT_FALSE(s.planar());
  EXPECT_EQ(s.periodicAxis(), -1);
  EXPECT_EQ(s.init, Eigen::Vector3d(0.3, 0.35, 0.2));
  EXPECT_EQ(s.init_rpy, kUpright);
  EXPECT_EQ(s.goal_rpy, kUpright);
  EXPECT_NEAR(robotSwing(s), std::sqrt(0.15 * 0.15 + 2 * 0.03 * 0.03), 1e-12);
  const std::string robot = "<robot><box size='0.2 0.02 0.02'/></robot>";
  const struct {
    std::string xml, expect;
  } cases[] = {
      {"<scene name='x' space='SE3' dim='2'><bounds min='0 0 0' max='1 1 1'/>" + robot +
           "<query init='.1 .1 .1 0 0 0' goal='.9 .9 .9 0 0 0'/></scene>",
       "does not fit space"},
      {"<scene name='x' space='SE3'><bounds min='0 0 0' max='1 1 1'/>" + robot +
           "<query init='.1 .1 .1' goal='.9 .9 .9'/></scene>",
       "'init': expected 6 numbers"},
      {"<scene name='x' space='SE3'><bounds min='0 0 0' max='1 1 1'/>" + robot +
           "<query init='.1 .1 .1 0 0 0' goal='.9 .9 .9 0 nan 0'/></scene>",
       "not a finite number"},
  };
  for (const auto& c : cases) test::expectSceneRefused(c.xml, c.expect, "x.xml:1");
}

// The server turns a pose's quaternion into the slice's rpy, the client a window's slice into its
// contact world's: rpyOf must give back the rotation, also at pitch ±π/2 where roll and yaw turn
// about one axis (the upright peg is there).
TEST(Se3Scene, RpyOfGivesBackTheRotationAlsoAtGimbalLock) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  for (int k = 0; k < 2000; ++k) {
    const double yaw = angle(rng), pitch = angle(rng) / 2, roll = angle(rng);  // last first: draw order
    Eigen::Vector3d rpy(roll, pitch, yaw);
    if (k % 4 == 1) rpy.y() = M_PI / 2;
    if (k % 4 == 2) rpy.y() = -M_PI / 2;
    const Eigen::Matrix3d R = rpyRotation(rpy);
    const Eigen::Vector3d back = rpyOf(R);
    ASSERT_TRUE(rpyRotation(back).isApprox(R, 1e-9))
        << "rpy " << rpy.transpose() << " read back as " << back.transpose();
    ASSERT_LE(std::abs(back.y()), M_PI / 2 + 1e-12);
  }
  EXPECT_TRUE(rpyOf(Eigen::Matrix3d::Identity()).isZero(1e-15));
  // Just short of the lock, where a branch on the lock would lose digits.
  for (const double off : {1e-6, 1e-9, 1e-10, 1e-12, 0.0})
    for (const double sign : {1.0, -1.0}) {
      const Eigen::Vector3d rpy(0.7, sign * (M_PI / 2 - off), -2.1);
      const Eigen::Matrix3d R = rpyRotation(rpy);
      ASSERT_TRUE(rpyRotation(rpyOf(R)).isApprox(R, 1e-12)) << "pitch " << rpy.y() << ": " << rpyOf(R).transpose();
    }
}

TEST(Se3Collision, ASlicesOrientationMatchesTheSeparatingAxisTest) {
  const Scene s = loadScene(kScenes + "/peg_se3.xml");
  CollisionChecker checker(s);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0), near(0.3, 0.7), angle(-kPi, kPi);
  int hits = 0, misses = 0;
  for (int k = 0; k < 200; ++k) {
    const double yaw = angle(rng), pitch = angle(rng) / 2, roll = angle(rng);  // last first: draw order
    const Eigen::Vector3d rpy(roll, pitch, yaw);
    checker.setOrientation(rpyRotation(rpy));
    for (int m = 0; m < 20; ++m) {
      const double qz = near(rng), qy = near(rng), qx = near(rng);  // last first: draw order
      const Eigen::Vector3d q(qx, qy, qz);
      const bool expected = pegHits(q, rpy);
      (expected ? hits : misses)++;
      ASSERT_EQ(checker.inCollision(q), expected)
          << "case " << k << "." << m << ": q = " << q.transpose() << ", rpy = " << rpy.transpose();
      if (!expected) {
        ASSERT_GT(checker.clearance(q), 0.0) << "case " << k << "." << m;
      }
    }
  }
  EXPECT_GT(hits, 400);
  EXPECT_GT(misses, 400);
  EXPECT_THROW(checker.setOrientation(Eigen::Matrix3d::Zero()), std::invalid_argument);
  CollisionChecker r3(loadScene(kScenes + "/hole3d.xml"));
  EXPECT_THROW(r3.setOrientation(Eigen::Matrix3d::Identity()), std::invalid_argument);
}

// Turned, then back at the identity: the robot is not left turned (an obstacle that is not an
// unrotated box, which a shortcut decides by boxes, shows it), against a checker that never turned.
TEST(Se3Collision, BackAtTheIdentityTheRobotIsNotLeftTurned) {
  Scene s = loadScene(kScenes + "/peg_se3.xml");
  Body turned;
  turned.name = "turned";
  Shape box;
  box.size = Eigen::Vector3d(0.1, 0.1, 0.1);
  box.pose.linear() = rpyRotation({0, 0, 0.3});
  box.pose.translation() = Eigen::Vector3d(0.5, 0.3, 0.25);
  turned.shapes.push_back(box);
  s.obstacles.push_back(turned);
  CollisionChecker checker(s);  // upright, init's
  checker.clearance({0.5, 0.3, 0.45});
  checker.proximity({0.5, 0.3, 0.45}, 0.05);
  checker.setOrientation(Eigen::Matrix3d::Identity());
  s.init_rpy.setZero();
  CollisionChecker fresh(s);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> x(0.2, 0.8), z(0.1, 0.4), r(0.0, 0.05);
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const double qz = z(rng), qy = x(rng), qx = x(rng);  // last coordinate first: draw order
    const Eigen::Vector3d q(qx, qy, qz);
    const double radius = r(rng);
    hits += fresh.inCollision(q);
    ASSERT_EQ(checker.inCollision(q), fresh.inCollision(q)) << "case " << k << ": q = " << q.transpose();
    ASSERT_EQ(checker.proximity(q, radius), fresh.proximity(q, radius)) << "case " << k << ": q = " << q.transpose();
    ASSERT_NEAR(checker.clearance(q), fresh.clearance(q), 1e-9) << "case " << k << ": q = " << q.transpose();
    ASSERT_NEAR(checker.penetrationBound(q), fresh.penetrationBound(q), 1e-9) << "case " << k;
  }
  EXPECT_GT(hits, 100);
}

// A rebuild cut short while the change put init in collision leaves no half-built tree behind:
// the next query plans afresh (an obstacle move in R3 and a new orientation in SE3 alike).
TEST(Se3Planner, ARebuildCutShortWhileInitCollidesPlansAfreshNextTime) {
  Scene s = loadScene(kScenes + "/peg_se3.xml");
  Body block;
  block.name = "block";
  Shape cube;
  cube.size = Eigen::Vector3d::Constant(0.04);
  cube.pose.translation() = Eigen::Vector3d(0.42, 0.35, 0.2);  // meets init's peg lying down
  block.shapes.push_back(cube);
  s.obstacles.push_back(block);
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved);
  EXPECT_EQ(p.setOrientation({0, 0, 0}, planner::Termination::afterAsked(1)), PlanStatus::InvalidQuery);
  EXPECT_EQ(p.setGoal({0.6, 0.7, 0.8}), PlanStatus::InvalidQuery) << p.message();  // lying, init still collides
  EXPECT_EQ(p.setOrientation(kUpright, planner::Termination::afterAsked(1)), PlanStatus::Timeout);
  EXPECT_EQ(p.setGoal({0.65, 0.7, 0.8}), PlanStatus::Solved) << p.message();
  KauthamPlanner r3(loadScene(kScenes + "/hole3d.xml"));
  ASSERT_EQ(r3.solve(), PlanStatus::Solved);
  Eigen::Isometry3d over = Eigen::Isometry3d::Identity();
  over.translation() = Eigen::Vector3d(0.2, 0.2, 0.15) - Eigen::Vector3d(0.71, 0.4, 0.7);  // the shelf onto init
  EXPECT_EQ(r3.moveObstacle(1, over, planner::Termination::afterAsked(1)), PlanStatus::InvalidQuery);
  EXPECT_EQ(r3.moveObstacle(1, Eigen::Isometry3d::Identity()), PlanStatus::Solved) << r3.message();
  EXPECT_EQ(r3.setGoal({0.8, 0.8, 0.85}), PlanStatus::Solved);
}

TEST(Se3Planner, ThePegPassesTheHoleUprightAndNotLyingDown) {
  const Scene s = loadScene(kScenes + "/peg_se3.xml");
  KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  EXPECT_EQ(p.orientation(), kUpright);
  EXPECT_EQ(p.stats().stalled_cells, 0u);
  bool throughPlate = false;
  for (const std::int32_t c : p.channel()) {
    const Eigen::Vector3d q = p.cell(c).centre;
    EXPECT_FALSE(pegHits(q, kUpright)) << "channel cell at " << q.transpose();
    if (std::fabs(q.z() - 0.5) < 0.04) {
      throughPlate = true;
      EXPECT_LT((q.head<2>() - Eigen::Vector2d(0.5, 0.5)).lpNorm<Eigen::Infinity>(), 0.05) << q.transpose();
    }
  }
  EXPECT_TRUE(throughPlate);
  EXPECT_EQ(p.setOrientation({0, 0, 0}), PlanStatus::NoChannel);
  EXPECT_EQ(p.setOrientation({0, 0, kPi / 2}), PlanStatus::NoChannel);  // lying, turned
  EXPECT_EQ(p.setOrientation({0, -kPi / 2, 0}), PlanStatus::Solved);    // upright, the other way up
  EXPECT_EQ(p.setOrientation(kUpright), PlanStatus::Solved);
  EXPECT_THROW(p.setOrientation({0, NAN, 0}), std::invalid_argument);
  KauthamPlanner r3(loadScene(kScenes + "/hole3d.xml"));
  EXPECT_THROW(r3.setOrientation({0, 0, 0}), std::invalid_argument);
}

// With the full build, a slice re-planned warm is the cold plan of that orientation, cell for
// cell, and it classified only part of the tree again; refined along the channel it is sound.
TEST(Se3Planner, AWarmSliceReplanEqualsAColdPlanCellForCell) {
  Scene s = loadScene(kScenes + "/peg_se3.xml");
  s.planner.refine = Refinement::Full;
  // A small block below the plate, turned: lying down, the peg reaches it from farther along x
  // than upright, so cells that were clear of it upright are not any more.
  Body block;
  block.name = "block";
  Shape cube;
  cube.size = Eigen::Vector3d::Constant(0.05);
  cube.pose.linear() = rpyRotation({0, 0, 0.3});  // not an unrotated box: no shortcut by boxes
  cube.pose.translation() = Eigen::Vector3d(0.75, 0.25, 0.2);
  block.shapes.push_back(cube);
  s.obstacles.push_back(block);
  // Flipped, lying down, then upright and turned a little about its axis.
  const Eigen::Vector3d orientations[] = {{0, -kPi / 2, 0}, {0, 0, 0}, {0, 1.570796, 0.02}};
  KauthamPlanner warm(s);
  ASSERT_EQ(warm.solve(), PlanStatus::Solved);
  for (const Eigen::Vector3d& rpy : orientations) {
    SCOPED_TRACE(::testing::Message() << "rpy " << rpy.transpose());
    const PlanStatus ws = warm.setOrientation(rpy);
    if (rpy.y() != 0) {
      EXPECT_GT(warm.stats().cells_reused, 100u);
    }
    Scene at = s;
    at.init_rpy = rpy;
    KauthamPlanner cold(at);
    ASSERT_EQ(cold.solve(), ws);
    expectSameCells(warm, cold);
  }
  s.planner.refine = Refinement::Channel;
  KauthamPlanner refined(s);
  ASSERT_EQ(refined.solve(), PlanStatus::Solved);
  for (const Eigen::Vector3d& rpy : orientations) {
    const PlanStatus st = refined.setOrientation(rpy);
    ASSERT_EQ(st, rpy.y() == 0 ? PlanStatus::NoChannel : PlanStatus::Solved) << rpy.transpose();
    if (st != PlanStatus::Solved) continue;
    EXPECT_EQ(refined.stats().stalled_cells, 0u);
    for (const std::int32_t c : refined.channel()) {
      EXPECT_TRUE(refined.passable(c));
      EXPECT_FALSE(pegHits(refined.cell(c).centre, rpy)) << refined.cell(c).centre.transpose();
    }
  }
}
