// The loop body of the device computer allocates nothing: simulated device, simulated operator,
// guidance with its filter and the per-tick collision check, over thousands of ticks.
#include <gtest/gtest.h>

#include "alloc_counter.h"  // replaces operator new for this binary
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/fault_device.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/sim_device.h"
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
