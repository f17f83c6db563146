// The client's 1 kHz loop body (GuidanceLoop::tick) as the client runs it: a planned scene's
// windows arrive from a network thread, a new world from a world thread, and a simulated hand on
// the simulated device is guided to the goal; the loop's own thread allocates nothing throughout.
// Only the network is left out: the windows are the server's encoding of a real plan, collected
// and installed as the client's network thread does.
#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <thread>

#include "alloc_counter.h"  // replaces operator new for this binary
#include "ariadne/guidance/heading.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/haptic/sim_device.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/wire/channel_codec.h"
#include "ariadne/wire/convert.h"
#include "guidance_loop.h"
#include "window_guidance.h"
#include "world_thread.h"

using namespace ariadne;
using namespace ariadne::client;

namespace {

struct LoopCase {
  const char* scene;
  wire::Method method;
};

std::string caseName(const testing::TestParamInfo<LoopCase>& info) {
  std::string s = std::string(info.param.scene) + "_" + wire::methodName(info.param.method);
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}

// The cells along the descent from `cur` to the goal, with two rings of neighbours (as the
// server's windows hold them, without its length limit).
std::vector<std::int32_t> descentWindow(const guidance::CellModel& m, std::int32_t cur) {
  std::set<std::int32_t> ids;
  for (std::int32_t c = cur, k = 0; c >= 0 && k < 100000; c = m.nextCell(c), ++k) {
    ids.insert(c);
    for (std::int32_t j : m.neighbours(c)) {
      ids.insert(j);
      for (std::int32_t i : m.neighbours(j)) ids.insert(i);
    }
    if (c == m.goal_cell) break;
  }
  return {ids.begin(), ids.end()};
}

class GuidanceLoopTick : public testing::TestWithParam<LoopCase> {};

}  // namespace

TEST_P(GuidanceLoopTick, AllocatesNothingWhileWindowsAndWorldsChangeAndTheHandReachesTheGoal) {
  const LoopCase& lc = GetParam();
  const Scene scene = loadScene(std::string(ARIADNE_SCENE_DIR) + "/" + lc.scene);
  planner::KauthamPlanner planner(scene);
  ASSERT_EQ(planner.solve(), planner::PlanStatus::Solved) << lc.scene;
  const guidance::CellModel model = planner::makeCellModel(planner);
  const bool se2 = scene.topology() == Space::SE2;
  std::vector<Eigen::Vector3d> path{scene.init};  // method 1: through the channel's cells
  for (const auto& c : planner::channelCells(planner)) path.push_back(c.centre);
  path.push_back(scene.goal);
  std::optional<double> cut;
  if (se2) {
    const double ends[2] = {scene.init.z(), scene.goal.z()};
    std::vector<double> headings;
    for (const auto& q : path) headings.push_back(q.z());
    cut = guidance::unrollCut(model, ends, headings);
  }
  // As the server's handshake and the client's run() set them up.
  haptic::SimDeviceParams dp;
  if (se2) dp = haptic::SimDeviceParams::turning(dp, 0.02);
  haptic::SimulatedDevice device(dp);
  ASSERT_EQ(device.open(), haptic::DeviceStatus::Ok);
  const DeviceCapabilities caps = device.capabilities();
  const guidance::WorkspaceMapping mapping = se2 ? guidance::turningMapping(scene, caps)
                                                 : guidance::WorkspaceMapping::fit(scene.lo, scene.hi, scene.dim, caps);
  const guidance::GuidanceGains gains = guidance::gainsInScene(guidance::GuidanceGains{}, mapping);
  const double heading_radius = se2 ? robotSwing(scene) : 0.0;
  ClientConfig cfg;
  cfg.method = lc.method;
  cfg.until_goal = true;
  const Scene guided = WorldMaker(scene, mapping, 0).scene(scene.goal, {}, std::nullopt, cut);
  Handoff handoff;
  const std::int32_t start = model.locate(scene.init, 0);
  ASSERT_GE(start, 0);
  const std::vector<std::int32_t> ids = descentWindow(model, start);
  // The network thread's part: a window installed (the second one a new epoch), the link heard.
  const auto install = [&](std::uint64_t epoch) {
    wire::WindowAssembler a(scene.dim, scene.lo, scene.hi);
    for (const wire::Envelope& e : wire::encodeWindow(model, ids, wire::WindowInfo{7, epoch, 0, start, {}, cut}, path))
      a.add(e.channel());
    ASSERT_TRUE(a.complete());
    Bundle& b = handoff.bundles.back();
    installWindow(b, a, lc.method, gains, scene.dim, 7, heading_radius);
    b.serial = epoch;
    ASSERT_NE(b.method, nullptr);
    handoff.bundles.publish();
  };
  install(1);
  GuidanceLoop loop(cfg, guided, mapping, gains, handoff, nullptr, &device, &device);
  haptic::MonotonicClock clock;
  handoff.loop_start_ns = clock.now();
  handoff.watchdog.heard(clock.now());
  WorldThread world(scene, mapping, cfg.op, handoff.worlds, loop.contact(), cfg.wall_reach);
  world.start();
  // The loop's thread asks (phase 1: a window of a new epoch, 3: a world for a new goal) and waits
  // for the answer without ticking: the ticks run faster than the clock, and in the client the
  // network's and world thread's work takes ticks of its own.
  std::atomic<int> phase{0};
  std::atomic<bool> done{false};
  std::thread net([&] {
    while (!done.load()) {
      handoff.watchdog.heard(clock.now());
      if (phase.load() == 1) {
        install(2);
        phase = 2;
      }
      if (phase.load() == 3) {  // the goal a millimetre on: the world thread builds a world for it
        world.follow(scene.goal + Eigen::Vector3d(1e-3, 0, 0), {}, std::nullopt, cut);
        phase = 4;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  const auto waitFor = [](const auto& ready) {  // at most 30 s
    for (int n = 0; n < 30000 && !ready(); ++n) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  };
  const double dt = 1e-3;
  std::uint64_t k = 0;
  g_counting_here = true;
  for (; k < 60000; ++k) {
    if (loop.tick(k, double(k) * dt, dt) == haptic::TickResult::Stop) break;
    if (k == 200) {
      phase = 1;
      waitFor([&] { return phase.load() == 2; });
    }
    if (k == 400) {
      phase = 3;
      waitFor([&] { return world.built() >= 1; });
    }
  }
  g_counting_here = false;
  done = true;
  net.join();
  world.stop();
  const LoopFigures f = loop.figures();
  EXPECT_EQ(g_allocations.load(), 0) << lc.scene << ": the loop's thread allocated over " << k << " ticks";
  EXPECT_TRUE(f.completed) << lc.scene << ": the hand did not reach the goal in " << k << " ticks";
  EXPECT_EQ(handoff.bundles.front().epoch, 2u) << "the loop never took the window of the new epoch";
  EXPECT_GE(f.worlds_taken, 1u) << "the world thread's world never reached the loop";
  EXPECT_GT(k, 400u) << "the run ended before the second window and the new world";
}

INSTANTIATE_TEST_SUITE_P(Spaces, GuidanceLoopTick,
                         testing::Values(LoopCase{"maze2d.xml", wire::METHOD_CHANNELS},
                                         LoopCase{"maze2d.xml", wire::METHOD_BALLS},
                                         LoopCase{"maze2d.xml", wire::METHOD_PATH},
                                         LoopCase{"hole3d.xml", wire::METHOD_CHANNELS},
                                         LoopCase{"doorway_se2.xml", wire::METHOD_CHANNELS},
                                         LoopCase{"doorway_se2.xml", wire::METHOD_BALLS}),
                         caseName);
