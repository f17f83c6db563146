// The server's planning worker (server/src/plan_pool.h) on its own, with its real thread: how SE3
// sessions move between plans as their objects turn (docs/protocol.md, Orientation slices). The
// process tests (test_split) show one session's slices re-planned warm; these the paths that
// take two: a turned session leaves the plan it shares for a new one, a second joins it within
// half a step, a slice with no path is published unsolved and said, a plan of one's own is
// re-planned warm.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <thread>

#include "ariadne/common/scene.h"
#include "plan_pool.h"

using namespace ariadne;
using namespace ariadne::server;

namespace {

const std::string kScenes = ARIADNE_SCENE_DIR;

// Polls until `done` holds, at most `seconds`: the worker runs the jobs on its own thread.
bool waitFor(const std::function<bool()>& done, double seconds = 20) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

Eigen::Quaterniond at(const Eigen::Vector3d& rpy) { return Eigen::Quaterniond(rpyRotation(rpy)); }

}  // namespace

TEST(PlanPoolSlices, SessionsMoveBetweenPlansAsTheirObjectsTurn) {
  const Scene scene = loadScene(kScenes + "/peg_se3.xml");
  const Eigen::Vector3d upright = scene.init_rpy;
  const Eigen::Vector3d yawed(upright.x(), upright.y(), 0.14);  // 8° about the vertical
  const Eigen::Vector3d near(upright.x(), upright.y(), 0.16);   // 1.1° on from it: within half the 5° step
  const Eigen::Vector3d lying = Eigen::Vector3d::Zero();        // no path
  PlanPool pool(scene, 5);
  pool.start();
  pool.post(Job{Job::Open, 1});
  pool.post(Job{Job::Open, 2});
  ASSERT_TRUE(waitFor([&] { return pool.snapshot(1) && pool.snapshot(2); }));
  // One goal, one method, one orientation: one plan, at init's slice.
  EXPECT_EQ(pool.snapshot(1).plan, pool.snapshot(2).plan);
  ASSERT_TRUE(pool.snapshot(1)->slice.has_value());
  EXPECT_LT(pool.snapshot(1)->slice->angularDistance(at(upright)), 1e-9);

  // Session 1 turns: it leaves the shared plan for one of its own at its orientation; session
  // 2 keeps the upright one.
  pool.post(Job{Job::Orient, 1, yawed});
  ASSERT_TRUE(waitFor([&] { return pool.snapshot(1)->slice->angularDistance(at(yawed)) < 1e-9; }));
  EXPECT_TRUE(pool.snapshot(1)->solved);
  EXPECT_NE(pool.snapshot(1).plan, pool.snapshot(2).plan);
  EXPECT_LT(pool.snapshot(2)->slice->angularDistance(at(upright)), 1e-9);
  EXPECT_EQ(pool.coldPlans(), 2u);  // the first, and session 1's own
  EXPECT_EQ(pool.warmSlices(), 0u);

  // Session 2 turns to within half a step of session 1's slice: it takes that plan as it is.
  pool.post(Job{Job::Orient, 2, near});
  ASSERT_TRUE(waitFor([&] { return pool.snapshot(2).plan == pool.snapshot(1).plan; }));
  EXPECT_LT(pool.snapshot(2)->slice->angularDistance(at(yawed)), 1e-9);

  // Session 1 lays its peg down: a new plan (the yawed one is shared), unsolved, and said.
  pool.post(Job{Job::Orient, 1, lying});
  ASSERT_TRUE(waitFor([&] { return pool.snapshot(1)->slice->angularDistance(at(lying)) < 1e-9; }));
  EXPECT_FALSE(pool.snapshot(1)->solved);
  EXPECT_TRUE(pool.snapshot(2)->solved);
  bool told = false;
  ASSERT_TRUE(waitFor([&] {
    for (const auto& n : pool.takeNotices())
      told = told || (n.session == 1 && n.reason.find("no path at this orientation") != std::string::npos);
    return told;
  }));

  // Session 2, alone on the yawed plan now, turns upright: its own plan re-planned warm, the
  // same plan's data replaced, solved again.
  const std::uint64_t before = pool.snapshot(2).epoch;
  pool.post(Job{Job::Orient, 2, upright});
  ASSERT_TRUE(waitFor([&] { return pool.snapshot(2)->slice->angularDistance(at(upright)) < 1e-9; }));
  EXPECT_TRUE(pool.snapshot(2)->solved);
  EXPECT_GT(pool.snapshot(2).epoch, before);
  EXPECT_EQ(pool.warmSlices(), 1u);
  EXPECT_EQ(pool.coldPlans(), 3u);  // the lying one was cold; joining planned nothing

  // Within the step of its slice, a request changes nothing.
  const std::uint64_t settled = pool.snapshot(2).epoch;
  pool.post(Job{Job::Orient, 2, Eigen::Vector3d(upright.x(), upright.y(), 0.02)});
  pool.post(Job{Job::Close, 1});
  ASSERT_TRUE(waitFor([&] { return !pool.snapshot(1); }));  // the close ran, after the request
  EXPECT_EQ(pool.snapshot(2).epoch, settled);
  pool.stop();
}
