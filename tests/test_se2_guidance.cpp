// SE2 guidance (docs/guidance.md, "Robots that turn"): the heading measured as an arc and
// unrolled at a cut the channel never crosses, the turning axis of the simulated device and its
// reading as a third axis, and the doorway experiment with every method.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ariadne/common/collision.h"
#include "ariadne/experiment/experiment.h"
#include "ariadne/guidance/heading.h"
#include "ariadne/haptic/sim_device.h"
#include "ariadne/haptic/turning.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"

using namespace ariadne;
using guidance::CellModel;
using Vec3 = Eigen::Vector3d;

namespace {

const std::string kDoorway = std::string(ARIADNE_SCENE_DIR) + "/doorway_se2.xml";

// θ's interval of a cell holds `theta` strictly inside, round the turn.
bool straddles(const Cell& c, double theta) {
  const double lo = c.centre.z() - 0.5 * c.size.z();
  const double t = guidance::unrolledHeading(theta, lo) - lo;
  return t > 1e-9 && t < c.size.z() - 1e-9;
}

// A ring of `n` cells round the turn at one (x, y), each a neighbour of the next; cells
// [first, last] (indices, wrapping) are the channel's.
CellModel ring(int n, int first, int last) {
  CellModel m;
  m.dim = 3;
  m.lo = Vec3(0, 0, -kPi);
  m.hi = Vec3(1, 1, kPi);
  const double w = 2 * kPi / n;
  for (int k = 0; k < n; ++k) {
    Cell c;
    c.centre = Vec3(0.5, 0.5, -kPi + (k + 0.5) * w);
    c.size = Vec3(1, 1, w);
    const bool inChannel = first <= last ? (k >= first && k <= last) : (k >= first || k <= last);
    c.cls = inChannel ? CellClass::Channel : CellClass::Free;
    m.cells.push_back(c);
    m.adj.push_back((k + n - 1) % n);
    m.adj.push_back((k + 1) % n);
    m.adj_offset.push_back(std::int32_t(m.adj.size()));
  }
  return m;
}

}  // namespace

TEST(Se2Heading, TheArcSceneChecksWhatTheSceneChecks) {
  const Scene s = loadScene(kDoorway);
  const double r = robotSwing(s);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> x(0, 1), th(-4 * kPi, 4 * kPi), cut(-kPi, kPi);
  for (int round = 0; round < 4; ++round) {
    const double c = cut(rng);
    const Scene a = headingInArc(s, r, c);
    EXPECT_NEAR(a.hi.z() - a.lo.z(), 2 * kPi * r, 1e-12);
    EXPECT_NEAR(guidance::headingInRadians(a.init, r).z(), s.init.z(), 1e-12);
    CollisionChecker plain(s), arc(a);
    int hits = 0;
    for (int k = 0; k < 3000; ++k) {
      const double qz = th(rng), qy = x(rng), qx = x(rng);  // last coordinate first: test_support.h, draw order
      const Vec3 q(qx, qy, qz);
      const Vec3 g = guidance::headingInArc(q, r, c);
      ASSERT_GE(g.z(), a.lo.z() - 1e-12);
      ASSERT_LT(g.z(), a.hi.z());
      const bool h = plain.inCollision(q);
      hits += h;
      ASSERT_EQ(h, arc.inCollision(g)) << "cut " << c << ", q " << q.transpose() << ", arc " << g.transpose();
      ASSERT_NEAR(wrapped(a, g + Vec3(0, 0, 2 * kPi * r)).z(), g.z(), 1e-9) << q.transpose();
    }
    EXPECT_GT(hits, 300);
    EXPECT_LT(hits, 2700);
  }
}

TEST(Se2Heading, TheCutStraddlesNoCellAndLeavesTheChannelWhole) {
  const Scene s = loadScene(kDoorway);
  planner::KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), planner::PlanStatus::Solved) << p.message();
  const CellModel m = planner::makeCellModel(p);
  const double ends[2] = {s.init.z(), s.goal.z()};
  const double cut = guidance::unrollCut(m, ends);
  for (const Cell& c : m.cells) ASSERT_FALSE(straddles(c, cut)) << "cell at " << c.centre.transpose();
  for (const Cell& c : planner::channelCells(p)) {
    const double lo = c.centre.z() - 0.5 * c.size.z(), hi = c.centre.z() + 0.5 * c.size.z();
    EXPECT_FALSE(guidance::unrolledHeading(cut, lo) <= hi) << "the cut " << cut << " meets a channel cell";
  }
  const double r = robotSwing(s);
  const CellModel a = guidance::headingInArc(m, r, cut);
  ASSERT_EQ(a.size(), m.size());
  std::size_t dropped = 0, across = 0;
  for (std::int32_t i = 0; i < std::int32_t(m.size()); ++i) {
    const Cell& c = a.cells[std::size_t(i)];
    EXPECT_GE(c.centre.z() - 0.5 * c.size.z(), a.lo.z() - 1e-9);
    EXPECT_LE(c.centre.z() + 0.5 * c.size.z(), a.hi.z() + 1e-9);
    for (std::int32_t j : a.neighbours(i)) {
      const Cell& d = a.cells[std::size_t(j)];
      EXPECT_LE(std::fabs(c.centre.z() - d.centre.z()), 0.5 * (c.size.z() + d.size.z()) + 1e-9);
    }
    dropped += m.neighbours(i).size() - a.neighbours(i).size();
    // Brute force: the pairs one of which starts at the cut and the other ends a turn on.
    auto edges = [&](const Cell& c) {
      const double u = guidance::unrolledHeading(c.centre.z(), cut);
      return std::pair{u - 0.5 * c.size.z(), u + 0.5 * c.size.z()};
    };
    for (std::int32_t j : m.neighbours(i)) {
      const auto [ilo, ihi] = edges(m.cells[std::size_t(i)]);
      const auto [jlo, jhi] = edges(m.cells[std::size_t(j)]);
      auto near = [](double x, double y) { return std::fabs(x - y) < 1e-9; };
      across += (near(ilo, cut) && near(jhi, cut + 2 * kPi)) || (near(jlo, cut) && near(ihi, cut + 2 * kPi));
    }
  }
  EXPECT_EQ(dropped, across);
  EXPECT_GT(dropped, 0u);  // the planner's neighbours wrap across ±π, and the cut is one such place
  const Vec3 goal = guidance::headingInArc(s.goal, r, cut);
  EXPECT_TRUE(a.cells[std::size_t(a.goal_cell)].contains(goal, 3));
}

TEST(Se2Heading, AChannelAcrossPiIsUnrolledAtTheOtherSide) {
  const CellModel m = ring(16, 14, 1);  // the channel takes the cells either side of ±π
  const double cut = guidance::unrollCut(m, {});
  EXPECT_NEAR(std::fabs(cut), 0.0, 2 * kPi / 16 + 1e-9) << cut;
  const CellModel a = guidance::headingInArc(m, 0.1, cut);
  // The channel is contiguous in the unrolled arc: 4 cells side by side.
  double lo = 1e9, hi = -1e9;
  for (const Cell& c : a.cells)
    if (c.cls == CellClass::Channel) {
      lo = std::min(lo, c.centre.z());
      hi = std::max(hi, c.centre.z());
    }
  EXPECT_NEAR(hi - lo, 3 * 0.1 * 2 * kPi / 16, 1e-9);
  const double path[3] = {3.0, -3.1, -2.9};  // a path the short way across ±π leaves it there too
  EXPECT_NEAR(std::fabs(guidance::unrollCut(ring(16, 3, 4), {}, path)), kPi / 2, kPi / 2);
}

TEST(Se2Heading, AChannelOnceRoundHasNoCutAndSaysSo) {
  try {
    guidance::unrollCut(ring(8, 0, 7), {});
    FAIL() << "a channel once round was unrolled";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("every heading"), std::string::npos) << e.what();
  }
  const double path[4] = {0.0, 2.0, -2.5, -0.5};  // once round the short way, step by step
  EXPECT_THROW(guidance::unrollCut(ring(8, 2, 2), {}, path), std::runtime_error);
}

TEST(TurningAxis, TorqueAboveFrictionTurnsTheStylusAsTorqueOverInertia) {
  haptic::SimDeviceParams p = haptic::SimDeviceParams::turning({}, 0.02);
  ASSERT_GT(p.caps.max_torque, 0);
  haptic::SimulatedDevice d(p);
  d.open();
  const double dt = 1e-3;
  d.setHandTorque(Vec3(0, 0, 0.5 * p.yaw_coulomb));  // below the friction: it sticks
  for (int k = 0; k < 100; ++k) d.step(dt);
  Vec3 w;
  ASSERT_EQ(d.angularVelocity(w), haptic::DeviceStatus::Ok);
  EXPECT_EQ(w.z(), 0.0);
  d.setHandTorque(Vec3::Zero());
  ASSERT_EQ(d.setTorque(Vec3(0, 0, 10)), haptic::DeviceStatus::Ok);  // clamped at the limit
  EXPECT_DOUBLE_EQ(d.motorTorque().z(), p.caps.max_torque);
  d.step(dt);
  d.angularVelocity(w);
  EXPECT_NEAR(w.z(), dt * (p.caps.max_torque - p.yaw_coulomb) / p.yaw_inertia, 1e-12);
  EXPECT_EQ(d.setTorque(Vec3(0, 0, NAN)), haptic::DeviceStatus::BadValue);
  EXPECT_EQ(d.motorTorque().z(), 0.0);
  // Sensed but not driven: the hand turns it, the motors do not.
  haptic::SimulatedDevice passive(haptic::SimDeviceParams::turning({}, 0.02, false));
  passive.open();
  EXPECT_EQ(passive.setTorque(Vec3(0, 0, 0.01)), haptic::DeviceStatus::Unavailable);
  passive.setHandTorque(Vec3(0, 0, 0.05));
  passive.step(dt);
  passive.angularVelocity(w);
  EXPECT_GT(w.z(), 0.0);
  haptic::SimulatedDevice none;
  none.open();
  EXPECT_EQ(none.angularVelocity(w), haptic::DeviceStatus::Unavailable);
  EXPECT_THROW(haptic::SimDeviceParams::turning({}, 0.0), std::invalid_argument);
}

TEST(TurningAxis, ReadsTheYawAsAnArcUnwrappedOverTurnsAndWritesItsForceAsATorque) {
  const double lever = 0.025;
  haptic::SimulatedDevice d(haptic::SimDeviceParams::turning({}, lever));
  d.open();
  haptic::TurningAxes axes(lever);
  axes.reset(d);
  d.setHandTorque(Vec3(0, 0, 0.05));
  double yaw = 0;  // integrated from the rate read each tick
  Vec3 p, v;
  for (int k = 0; k < 6000; ++k) {
    d.step(1e-3);
    ASSERT_EQ(axes.read(d, p, v), haptic::DeviceStatus::Ok);
    yaw += 1e-3 * v.z() / lever;
  }
  ASSERT_GT(yaw, 3 * 2 * kPi) << "the stylus should have turned more than three times";
  EXPECT_NEAR(p.z(), lever * yaw, 1e-9);
  d.setHandTorque(Vec3::Zero());
  ASSERT_EQ(axes.write(d, Vec3(0.1, -0.2, 0.3)), haptic::DeviceStatus::Ok);
  EXPECT_TRUE(d.motorForce().isApprox(Vec3(0.1, -0.2, 0)));
  EXPECT_NEAR(d.motorTorque().z(), lever * 0.3, 1e-15);
  EXPECT_TRUE(axes.felt(d).isApprox(Vec3(0.1, -0.2, 0.3)));
  EXPECT_EQ(axes.write(d, Vec3(0, NAN, 0)), haptic::DeviceStatus::BadValue);
  EXPECT_EQ(d.motorForce().norm() + std::fabs(d.motorTorque().z()), 0.0);
  // A device with no turning axis: the arc stays 0, the force is still written.
  haptic::SimulatedDevice plain;
  plain.open();
  axes.reset(plain);
  EXPECT_EQ(axes.read(plain, p, v), haptic::DeviceStatus::Ok);
  EXPECT_EQ(p.z(), 0.0);
  EXPECT_EQ(axes.write(plain, Vec3(0.1, 0, 0.3)), haptic::DeviceStatus::Ok);
  EXPECT_TRUE(plain.motorForce().isApprox(Vec3(0.1, 0, 0)));
  EXPECT_THROW(haptic::TurningAxes(-1), std::invalid_argument);
}

// The bar: 20 seeded trials a method, each guided one reaching the goal every time with
// no collision, the unguided person colliding; the logs in radians, the bar turned in the door.
TEST(Se2Experiment, EveryGuidedMethodTurnsTheBarThroughTheDoorwayWithoutCollision) {
  const Scene s = loadScene(kDoorway);
  experiment::ExperimentConfig cfg;
  experiment::Experiment e(s, cfg, experiment::parseMethods("all"));
  EXPECT_EQ(e.guidedScene().heading_scale, robotSwing(s));
  int unguided = 0;
  for (const auto m : experiment::parseMethods("all")) {
    for (int k = 0; k < 20; ++k) {
      const experiment::TrialResult r = e.run(m, k);
      double doorHeading = 10;
      for (const Vec3& q : r.trajectory) {
        ASSERT_GE(q.z(), -kPi);
        ASSERT_LT(q.z(), kPi);
        if (std::fabs(q.x() - 0.5) < 0.01) doorHeading = std::min(doorHeading, std::fabs(wrapAngle(q.z())));
      }
      if (m == experiment::Method::None) {
        unguided += r.collisions + !r.completed;
        continue;
      }
      EXPECT_TRUE(r.completed) << toString(m) << " trial " << k;
      EXPECT_EQ(r.collisions, 0) << toString(m) << " trial " << k;
      EXPECT_LT(doorHeading, 0.75) << toString(m) << " trial " << k << ": the bar did not turn in the doorway";
    }
  }
  EXPECT_GT(unguided, 10) << "the unguided person should collide or fail";
}

// Without torque the person is shown the heading and turns to it: guided along the channels
// every trial still reaches the goal.
TEST(Se2Experiment, WithoutTorqueTheShownHeadingLeadsTheTurn) {
  experiment::ExperimentConfig cfg;
  cfg.torque = false;
  experiment::Experiment e(loadScene(kDoorway), cfg, experiment::parseMethods("channels"));
  EXPECT_EQ(e.config().device.caps.max_torque, 0.0);
  EXPECT_TRUE(e.config().device.caps.orientation);
  for (int k = 0; k < 5; ++k) {
    const experiment::TrialResult r = e.run(experiment::Method::Channels, k);
    EXPECT_TRUE(r.completed) << "trial " << k;
    EXPECT_EQ(r.collisions, 0) << "trial " << k;
  }
}

// The person turns the stylus to a heading shown, after their reaction time, in place of their
// own route's; with none shown they keep to their own.
TEST(Se2Operator, TurnsTheStylusToAShownHeading) {
  const Scene s = loadScene(kDoorway);
  const double r = robotSwing(s);
  const Scene a = headingInArc(s, r, 0.0);
  DeviceCapabilities caps;
  guidance::WorkspaceMapping map = guidance::WorkspaceMapping::fit(s.lo, s.hi, 2, caps);
  map.dim = 3;
  map.offset.z() = a.init.z();
  const double lever = r / map.scale;
  haptic::SimulatedOperator person(a, map);
  auto arcAfter = [&](double shown, double seconds) {
    haptic::SimulatedDevice d(haptic::SimDeviceParams::turning({}, lever, false));
    d.addMass(person.params().mass);
    d.addInertia(person.params().mass * lever * lever);
    d.open();
    d.place(map.toDevice(a.init).cwiseProduct(Vec3(1, 1, 0)));
    haptic::TurningAxes axes(lever);
    axes.reset(d);
    person.reset(3);
    Vec3 p, v;
    for (int k = 0; k < int(seconds * 1000); ++k) {
      axes.read(d, p, v);
      person.showHeading(shown);
      haptic::stepSimulatedTurningHand(d, person, axes, p, v, false, 1e-3, p);
    }
    axes.read(d, p, v);
    return p.z();
  };
  const double shown = 0.004;  // device metres of arc: 0.004 / lever radians
  const double own = arcAfter(NAN, 0.6), turned = arcAfter(shown, 0.6);
  EXPECT_NEAR(turned, shown, 0.0015) << "own route's arc " << own;
  EXPECT_GT(std::fabs(turned - own), 0.002) << "the shown heading made no difference";
}
