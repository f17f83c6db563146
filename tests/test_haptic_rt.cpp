// The loop body of the device computer allocates nothing: simulated device, simulated operator,
// guidance with its filter and the per-tick collision check, over thousands of ticks.
#include <gtest/gtest.h>

#include "alloc_counter.h"  // replaces operator new for this binary
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/fault_device.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/sim_device.h"
#include "ariadne/haptic/turning.h"
#include "ariadne/guidance/heading.h"
#include "guidance_fixture.h"

using namespace ariadne;

TEST(HapticLoopBody, NoHeapAllocationOverAGuidedTrial) {
  test::GuidedScene s(std::string(ARIADNE_SCENE_DIR) + "/maze2d.xml");
  DeviceCapabilities caps;
  const auto map = guidance::WorkspaceMapping::fit(s.scene.lo, s.scene.hi, s.scene.dim, caps);
  haptic::SimulatedOperator op(s.scene, map);
  haptic::SimulatedDevice dev;
  dev.addMass(op.params().mass);
  dev.open();
  dev.place(map.toDevice(s.scene.init));
  guidance::GuidanceRenderer renderer;
  renderer.configure(caps, guidance::gainsInScene(guidance::GuidanceGains{}, map), 0.2, map);
  renderer.select(&s.channels);
  CollisionChecker checker(s.scene);
  op.reset(5);
  haptic::SimClock clock;
  haptic::LoopStats stats;
  int collisions = 0;
  auto body = [&](std::uint64_t, double, double dt) {
    Eigen::Vector3d p, v;
    dev.position(p);
    dev.velocity(v);
    const Eigen::Vector3d q = map.toScene(p);
    const bool hit = checker.inCollision(q);
    collisions += hit;
    dev.setForce(map.forceToDevice(renderer.render(q, map.velocityToScene(v), dt)));
    dev.setHandForce(op.handForce(dt, p, v, dev.motorForce(), hit));
    dev.step(dt);
    return haptic::TickResult::Continue;
  };
  g_allocations = 0;
  g_counting = true;
  haptic::runDeadlineLoop(clock, 1000000, 8000, body, stats);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(stats.ticks, 8000u);
  Eigen::Vector3d p;
  dev.position(p);
  EXPECT_GT((map.toScene(p) - s.scene.init).norm(), 0.1);  // it did move along
}

// SE2: the turning axis read and driven as the heading's arc, the shown heading and the turned
// robot's collision check, tick after tick, allocate nothing either.
TEST(HapticLoopBody, NoHeapAllocationOverAGuidedTurn) {
  test::GuidedScene s(std::string(ARIADNE_SCENE_DIR) + "/doorway_se2.xml");
  const double r = robotSwing(s.scene), cut = guidance::unrollCut(s.model, std::vector<double>{s.scene.init.z()});
  const Scene arc = headingInArc(s.scene, r, cut);
  const guidance::CellModel model = guidance::headingInArc(s.model, r, cut);
  DeviceCapabilities caps;
  auto map = guidance::WorkspaceMapping::fit(s.scene.lo, s.scene.hi, 2, caps);
  map.dim = 3;
  map.offset.z() = arc.init.z();
  const double lever = r / map.scale;
  guidance::ChannelGuidance channels;
  channels.install(&model, guidance::gainsInScene(guidance::GuidanceGains{}, map));
  haptic::SimulatedOperator op(arc, map);
  haptic::SimulatedDevice dev(haptic::SimDeviceParams::turning({}, lever));
  dev.addMass(op.params().mass);
  dev.addInertia(op.params().mass * lever * lever);
  dev.open();
  dev.place(map.toDevice(arc.init).cwiseProduct(Eigen::Vector3d(1, 1, 0)));
  haptic::TurningAxes axes(lever);
  axes.reset(dev);
  guidance::GuidanceRenderer renderer;
  renderer.configure(caps, guidance::gainsInScene(guidance::GuidanceGains{}, map), 0.2, map);
  renderer.select(&channels);
  CollisionChecker checker(arc);
  op.reset(5);
  haptic::SimClock clock;
  haptic::LoopStats stats;
  auto body = [&](std::uint64_t k, double, double dt) {
    Eigen::Vector3d p, v;
    axes.read(dev, p, v);
    const Eigen::Vector3d q = map.toScene(p);
    const bool hit = checker.inCollision(q);
    const Eigen::Vector3d f = map.forceToDevice(renderer.render(q, map.velocityToScene(v), dt));
    axes.write(dev, f);
    if (k % 2) op.showHeading(p.z() + f.z() / 300.0);  // the shown heading's path, every other tick
    haptic::stepSimulatedTurningHand(dev, op, axes, p, v, hit, dt, p);
    return haptic::TickResult::Continue;
  };
  g_allocations = 0;
  g_counting = true;
  haptic::runDeadlineLoop(clock, 1000000, 3000, body, stats);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  Eigen::Vector3d p, v;
  axes.read(dev, p, v);
  EXPECT_GT((map.toScene(p) - arc.init).norm(), 0.1);  // it did move along
}

// The fault-injection device's every call, through each planned failure and back, allocates
// nothing either.
TEST(HapticLoopBody, TheFaultInjectingDeviceAllocatesNothing) {
  haptic::SimulatedDevice sim;
  sim.open();
  const haptic::FaultPlan plan = haptic::FaultPlan::parse("fault@100,return@200,nan@300,range@400,disconnect@500");
  haptic::FaultInjectingDevice dev(sim, plan);
  int bad = 0;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 1000; ++k) {
    Eigen::Vector3d p, v;
    std::uint32_t buttons = 0;
    const haptic::DeviceStatus s = dev.position(p);
    dev.velocity(v);
    dev.buttons(buttons);
    dev.setForce(Eigen::Vector3d(0.5, 0, 0));
    bad += s != haptic::DeviceStatus::Ok || !p.allFinite();
    sim.step(1e-3);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(bad, 100 + 100 + 501);  // faulted, NaN, then unplugged from the 500th read on
}
