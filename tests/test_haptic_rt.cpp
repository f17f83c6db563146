// The loop body of the device computer allocates nothing: simulated device, simulated operator,
// guidance with its filter and the per-tick collision check, over thousands of ticks.
#include <gtest/gtest.h>

#include "alloc_counter.h"  // replaces operator new for this binary
#include "ariadne/guidance/renderer.h"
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
