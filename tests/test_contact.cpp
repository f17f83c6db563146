// Contact with the virtual environment: the proxy (god-object) stays on the free side of real
// FCL geometry, slides along walls, stops in corners, is not passed through a thin plate at any
// speed, lets itself out of an obstacle moved into it, and the contact it renders is passive.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "alloc_counter.h"
#include "ariadne/common/collision.h"
#include "ariadne/common/scene.h"
#include "ariadne/haptic/contact.h"
#include "ariadne/haptic/sim_device.h"

using namespace ariadne;
using haptic::ContactRenderer;
using haptic::ContactState;
using Vec3 = Eigen::Vector3d;

namespace {

// A 2-D scene on [0, 1]², a sphere robot of radius 0.02, and the obstacles given as XML.
Scene scene2d(const std::string& obstacles) {
  return parseScene(
      "<scene name='c' dim='2'><bounds min='0 0' max='1 1' z='0'/>"
      "<robot name='r'><sphere radius='0.02'/></robot>" +
          obstacles + "<query init='0.1 0.5' goal='0.9 0.5'/></scene>",
      "contact.xml");
}

guidance::WorkspaceMapping unitMapping(int dim = 2) {
  guidance::WorkspaceMapping m;
  m.dim = dim;
  return m;
}

constexpr double kRadius = 0.02;
const std::string kWall =
    "<obstacle name='wall'><box size='0.1 1 0.1' xyz='0.55 0.5 0'/></obstacle>";  // x ∈ [0.5, 0.6]

}  // namespace

TEST(Contact, AWallHoldsTheProxyOnItsFreeSideAndPushesTheDeviceOut) {
  const Scene s = scene2d(kWall);
  CollisionChecker checker(s);
  ContactRenderer c;
  c.configure(DeviceCapabilities{}, unitMapping(), kRadius);
  c.prepare(checker);
  c.reset(&checker, {0.3, 0.5, 0});
  // The device walks into the wall at 0.1 m/s, 3 cm deep.
  Vec3 f = Vec3::Zero();
  for (int k = 0; k <= 2500; ++k) {
    const Vec3 q(std::min(0.3 + 1e-4 * k, 0.4825), 0.5, 0);
    f = c.update(q, Vec3(0.1, 0, 0), 1e-3);
    ASSERT_FALSE(checker.inCollision(c.proxy())) << "tick " << k << ": proxy at " << c.proxy().transpose();
  }
  // The robot's surface at x = 0.5 - r: the proxy stands there, within the skin.
  EXPECT_NEAR(c.proxy().x(), 0.5 - kRadius, 0.05 * kRadius + 1e-6);
  EXPECT_NEAR(c.proxy().y(), 0.5, 1e-9);
  EXPECT_EQ(c.state(), ContactState::Touching);
  EXPECT_NEAR(c.depth(), 0.4825 - c.proxy().x(), 1e-9);
  // The spring pushes back along -x, at the contact stiffness (the device is at rest: no damping).
  const Vec3 rest = c.update({0.4825, 0.5, 0}, Vec3::Zero(), 1e-3);
  EXPECT_LT(rest.x(), 0);
  EXPECT_NEAR(rest.x(), -haptic::ContactParams{}.stiffness * c.depth(), 1e-6);
  EXPECT_NEAR(rest.y(), 0, 1e-9);
  // Back in free space the proxy is the device again and nothing is felt.
  const Vec3 free = c.update({0.3, 0.5, 0}, Vec3::Zero(), 1e-3);
  EXPECT_EQ(c.state(), ContactState::Free);
  EXPECT_TRUE(free.isZero());
  EXPECT_TRUE(c.proxy().isApprox(Vec3(0.3, 0.5, 0)));
}

TEST(Contact, TheProxySlidesAlongAWallAndStopsInACorner) {
  // The wall of the test above, and a floor y ∈ [0.2, 0.3] left of it: a concave corner.
  const Scene s = scene2d(kWall + "<obstacle name='floor'><box size='0.5 0.1 0.1' xyz='0.25 0.25 0'/></obstacle>");
  CollisionChecker checker(s);
  ContactRenderer c;
  c.configure(DeviceCapabilities{}, unitMapping(), kRadius);
  c.prepare(checker);
  c.reset(&checker, {0.3, 0.5, 0});
  // Diagonally into the wall: the proxy slides down it (its y follows the device's).
  for (int k = 1; k <= 300; ++k) {
    c.update(Vec3(0.3 + 1e-3 * k, 0.5 - 0.5e-3 * k, 0), Vec3(1, -0.5, 0), 1e-3);
    ASSERT_FALSE(checker.inCollision(c.proxy())) << "tick " << k;
  }
  EXPECT_NEAR(c.proxy().x(), 0.5 - kRadius, 0.05 * kRadius + 1e-6);
  EXPECT_NEAR(c.proxy().y(), 0.35, 1e-3) << "the proxy did not slide along the wall";
  // On into the corner and beyond both surfaces: the proxy stops in the corner.
  for (int k = 1; k <= 300; ++k) {
    c.update(Vec3(0.6, 0.35 - 1e-3 * k, 0), Vec3(0, -1, 0), 1e-3);
    ASSERT_FALSE(checker.inCollision(c.proxy())) << "tick " << k;
  }
  EXPECT_NEAR(c.proxy().x(), 0.5 - kRadius, 0.1 * kRadius);
  EXPECT_NEAR(c.proxy().y(), 0.3 + kRadius, 0.1 * kRadius);
  EXPECT_EQ(c.state(), ContactState::Touching);
}

TEST(Contact, AThinPlateIsNotPassedAtAnySpeed) {
  // A plate 1 mm thick; the device crosses it in one tick (20 m/s) and in one step of 0.2 m.
  const Scene s = scene2d("<obstacle name='plate'><box size='0.001 1 0.1' xyz='0.5 0.5 0'/></obstacle>");
  CollisionChecker checker(s);
  for (double step : {0.02, 0.2}) {
    ContactRenderer c;
    c.configure(DeviceCapabilities{}, unitMapping(), kRadius);
    c.prepare(checker);
    c.reset(&checker, {0.3, 0.5, 0});
    for (int k = 1; k <= 20; ++k) {
      c.update(Vec3(std::min(0.3 + step * k, 0.9), 0.5, 0), Vec3(step / 1e-3, 0, 0), 1e-3);
      ASSERT_FALSE(checker.inCollision(c.proxy())) << "step " << step << ", tick " << k;
      ASSERT_LT(c.proxy().x(), 0.5) << "step " << step << ": the proxy passed the plate at tick " << k;
    }
    EXPECT_EQ(c.state(), ContactState::Touching);
  }
}

TEST(Contact, AnObstacleMovedIntoTheProxyLetsItOutWithoutAForce) {
  const Scene s = scene2d(kWall);
  CollisionChecker checker(s);
  ContactRenderer c;
  c.configure(DeviceCapabilities{}, unitMapping(), kRadius);
  c.prepare(checker);
  c.reset(&checker, {0.3, 0.5, 0});
  c.update({0.3, 0.5, 0}, Vec3::Zero(), 1e-3);
  // The wall (its box 0.55 along the body's x) jumps onto the robot: centred at x = 0.3.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Vec3(-0.25, 0, 0);
  checker.setObstaclePose(0, pose);
  c.setWorld(&checker);
  EXPECT_TRUE(checker.inCollision(c.proxy()));
  // Inside, nothing pushes: the proxy follows the device out to the left.
  double worst = 0;
  for (int k = 1; k <= 200; ++k) {
    const Vec3 q(0.3 - 1e-3 * k, 0.5, 0);
    worst = std::max(worst, c.update(q, Vec3(-1, 0, 0), 1e-3).norm());
    if (!checker.inCollision(c.proxy())) break;
  }
  EXPECT_EQ(worst, 0.0);
  EXPECT_FALSE(checker.inCollision(c.proxy()));
  // Out, the wall holds again: back to the right, the proxy stops at the wall's left face.
  for (int k = 1; k <= 200; ++k) {
    c.update(Vec3(c.proxy().x() + 1e-4 * k, 0.5, 0), Vec3(0.1, 0, 0), 1e-3);
    ASSERT_FALSE(checker.inCollision(c.proxy())) << "tick " << k;
  }
  EXPECT_EQ(c.state(), ContactState::Touching);
  EXPECT_LT(c.proxy().x(), 0.25 - kRadius + 1e-6);
}

// A hand pushing into the wall with a constant 2 N on the simulated device: the device settles at
// rest against the wall (no buzzing), and the passivity observer never sees the contact give back
// more energy than it took.
TEST(Contact, AHandPushingAtConstantForceSettlesAndTheContactStaysPassive) {
  const Scene s = scene2d(kWall);
  CollisionChecker checker(s);
  haptic::SimDeviceParams dp;
  dp.caps.workspace_lo = Vec3(-1, -1, -1);
  dp.caps.workspace_hi = Vec3(2, 2, 2);
  haptic::SimulatedDevice device(dp);
  device.addMass(0.1);
  device.open();
  device.place({0.45, 0.5, 0});
  ContactRenderer c;
  c.configure(dp.caps, unitMapping(), kRadius);
  c.prepare(checker);
  c.reset(&checker, {0.45, 0.5, 0});
  double worstEnergy = 0, lastSecondSpan = 0, lo = 1e9, hi = -1e9;
  for (int k = 0; k < 4000; ++k) {
    Vec3 p, v;
    device.position(p);
    device.velocity(v);
    device.setForce(c.update(p, v, 1e-3));
    device.setHandForce(Vec3(2.0, 0, 0));
    device.step(1e-3);
    worstEnergy = std::max(worstEnergy, c.observedEnergy());
    if (k >= 3000) {
      lo = std::min(lo, p.x());
      hi = std::max(hi, p.x());
    }
  }
  lastSecondSpan = hi - lo;
  Vec3 v;
  device.velocity(v);
  EXPECT_LE(worstEnergy, 1e-12) << "the contact returned more energy than it took";
  EXPECT_LT(std::abs(v.x()), 1e-4) << "the device did not come to rest";
  EXPECT_LT(lastSecondSpan, 1e-5) << "the device still moves against the wall (buzzing)";
  // At rest the wall holds the hand's 2 N (less what friction holds): depth ≈ F / k.
  EXPECT_NEAR(c.depth() * haptic::ContactParams{}.stiffness, 2.0, 0.3);
  EXPECT_FALSE(checker.inCollision(c.proxy()));
}

TEST(Contact, SeededRandomMotionsNeverPutTheProxyInAnObstacle) {
  const Scene s = loadScene(ARIADNE_SCENE_DIR "/maze2d.xml");
  CollisionChecker checker(s);
  const Eigen::AlignedBox3d rb = checker.robotBox();
  const double radius = std::min(rb.sizes().x(), rb.sizes().y()) / 2;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> step(0, 0.004);  // scene metres a tick: up to a wall's width
    ContactRenderer c;
    c.configure(DeviceCapabilities{}, unitMapping(), radius);
    c.prepare(checker);
    c.reset(&checker, s.init);
    Vec3 q = s.init;
    for (int k = 0; k < 3000; ++k) {
      const Vec3 prev = q;
      const double sy = step(rng), sx = step(rng);  // last coordinate first: test_support.h, draw order
      q += Vec3(sx, sy, 0);
      q = q.cwiseMax(s.lo).cwiseMin(s.hi);
      c.update(q, (q - prev) / 1e-3, 1e-3);
      ASSERT_FALSE(checker.inCollision(c.proxy()))
          << "seed " << seed << ", tick " << k << ": proxy " << c.proxy().transpose() << ", device " << q.transpose();
    }
  }
}

// The tick allocates nothing, in free space and pressing into walls: box, sphere and cylinder
// robots against unrotated and rotated box walls (the ladder's grown robots are prepared at
// setup; the checker's exact primitive tests need no FCL narrow phase, which allocates on a hit).
TEST(Contact, TheTickAllocatesNothingPressingIntoWalls) {
  const char* robots[] = {"<box size='0.04 0.04 0.04'/>", "<sphere radius='0.02'/>",
                          "<cylinder radius='0.02' length='0.05'/>"};
  const char* walls[] = {"<obstacle name='wall'><box size='0.1 1 0.1' xyz='0.55 0.5 0'/></obstacle>",
                         "<obstacle name='wall'><box size='0.1 1 0.1' xyz='0.55 0.5 0' rpy='0 0 0.3'/></obstacle>"};
  for (const char* robot : robots)
    for (const char* wall : walls) {
      const Scene s = parseScene(std::string("<scene name='c' dim='2'><bounds min='0 0' max='1 1' z='0'/>"
                                             "<robot name='r'>") +
                                     robot + "</robot>" + wall + "<query init='0.1 0.5' goal='0.9 0.5'/></scene>",
                                 "walls.xml");
      CollisionChecker checker(s);
      ContactRenderer c;
      c.configure(DeviceCapabilities{}, unitMapping(), kRadius);
      c.prepare(checker);
      c.reset(&checker, {0.3, 0.5, 0});
      std::mt19937_64 rng(3);
      std::normal_distribution<double> step(0, 0.003);
      Vec3 q(0.3, 0.5, 0);
      int touching = 0;
      g_allocations = 0;
      g_counting = true;
      for (int k = 0; k < 5000; ++k) {
        q += Vec3(std::abs(step(rng)) * 0.3, step(rng), 0);  // drifting right, into the wall
        q = q.cwiseMin(Vec3(0.55, 0.9, 0)).cwiseMax(Vec3(0.1, 0.1, 0));
        c.update(q, Vec3::Zero(), 1e-3);
        touching += c.state() == ContactState::Touching;
        (void)checker.inCollision(c.proxy());  // as the loop's own collision count asks
      }
      g_counting = false;
      EXPECT_EQ(g_allocations.load(), 0) << robot << " against " << wall;
      EXPECT_GT(touching, 1000) << robot << " against " << wall << ": the walk never pressed into the wall";
    }
}

// The same in 3-D against every kind of shape a scene may hold, in any pose: box, sphere and
// cylinder robots (one of them tilted) against tilted boxes, spheres, upright and tilted
// cylinders and a triangle mesh, the device pressing into each and sliding along it.
TEST(Contact, TheTickAllocatesNothingAgainstAnyShapeInAnyPose) {
  const char* robots[] = {"<box size='0.04 0.04 0.04'/>", "<sphere radius='0.02'/>",
                          "<cylinder radius='0.02' length='0.05'/>",
                          "<cylinder radius='0.02' length='0.05' rpy='0.5 0.3 0'/>"};
  const std::string mesh = std::string(ARIADNE_SCENE_DIR) + "/plate_with_hole.stl";
  const std::string walls[] = {
      "<box size='0.1 1 1' xyz='0.55 0.5 0.5' rpy='0.2 0.3 0.1'/>", "<sphere radius='0.3' xyz='0.8 0.5 0.5'/>",
      "<cylinder radius='0.3' length='1' xyz='0.8 0.5 0.5'/>",
      "<cylinder radius='0.3' length='1' xyz='0.8 0.5 0.5' rpy='0.4 0 0.2'/>",
      // The plate (x, y in [-0.5, 0.5] about its centre, 0.04 thick) stood up: its face at x = 0.48.
      "<mesh file='" + mesh + "' scale='1' xyz='0.5 0.5 0.5' rpy='0 1.5707963 0'/>"};
  for (const char* robot : robots)
    for (const std::string& wall : walls) {
      const Scene s = parseScene(std::string("<scene name='c' dim='3'><bounds min='0 0 0' max='1 1 1'/>"
                                             "<robot name='r'>") +
                                     robot + "</robot><obstacle name='wall'>" + wall +
                                     "</obstacle><query init='0.1 0.5 0.5' goal='0.9 0.5 0.5'/></scene>",
                                 "shapes.xml");
      CollisionChecker checker(s);
      ContactRenderer c;
      c.configure(DeviceCapabilities{}, unitMapping(3), kRadius);
      c.prepare(checker);
      c.reset(&checker, {0.3, 0.3, 0.5});
      std::mt19937_64 rng(5);
      std::normal_distribution<double> step(0, 0.003);
      Vec3 q(0.3, 0.3, 0.5);  // beside the plate's hole, which spans y and z in [0.4, 0.6]
      int touching = 0;
      g_allocations = 0;
      g_counting = true;
      for (int k = 0; k < 2000; ++k) {
        q += Vec3(std::abs(step(rng)) * 0.3, step(rng), step(rng));  // drifting right, into the wall
        q = q.cwiseMin(Vec3(0.62, 0.34, 0.8)).cwiseMax(Vec3(0.1, 0.2, 0.2));
        c.update(q, Vec3::Zero(), 1e-3);
        touching += c.state() == ContactState::Touching;
        (void)checker.inCollision(c.proxy());
      }
      g_counting = false;
      EXPECT_EQ(g_allocations.load(), 0) << robot << " against " << wall;
      EXPECT_GT(touching, 300) << robot << " against " << wall << ": the walk never pressed into the wall";
      EXPECT_FALSE(checker.inCollision(c.proxy())) << robot << " against " << wall;
    }
}

TEST(Contact, WhatTheDeviceCannotRenderIsRefusedNamingIt) {
  ContactRenderer c;
  haptic::ContactParams p;
  p.stiffness = 5000;
  try {
    c.configure(DeviceCapabilities{}, unitMapping(), 0.02, p);
    FAIL() << "a stiffness above the device's was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_stiffness"), std::string::npos) << e.what();
  }
  p = {};
  p.damping = 100;
  EXPECT_THROW(c.configure(DeviceCapabilities{}, unitMapping(), 0.02, p), std::invalid_argument);
  EXPECT_THROW(c.configure(DeviceCapabilities{}, unitMapping(), 0, {}), std::invalid_argument);
  // Before configure/reset, or with non-finite input, a tick renders nothing.
  EXPECT_TRUE(c.update(Vec3(NAN, 0, 0), Vec3::Zero(), 1e-3).isZero());
}
