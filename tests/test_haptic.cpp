// The device side: deadline arithmetic and the loop over a scripted clock, the lateness
// histogram, the simulated device's limits, the workspace mapping, and the simulated operator.
#include <gtest/gtest.h>

#include <cmath>

#include "ariadne/common/collision.h"
#include "ariadne/common/error.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/fault_device.h"
#include "ariadne/haptic/sim_device.h"
#include "test_support.h"

using namespace ariadne;
using namespace ariadne::haptic;

namespace {
const std::string kScenes = ARIADNE_SCENE_DIR;
constexpr std::int64_t kMs = 1000000;

// What loading `text` as the operator file `file` says: the InputError's message, or "accepted".
std::string loadMessage(const std::string& file, const std::string& text) {
  try {
    OperatorParams::load(test::writeFile(file, text), OperatorParams{});
  } catch (const InputError& e) {
    return std::string(e.what());
  }
  return std::string("accepted");
}
}  // namespace

// --- deadline arithmetic ---

TEST(Deadline, OnTimeTickAdvancesOnePeriod) {
  const auto s = advanceDeadline(5 * kMs, 5 * kMs + 300000, kMs);
  EXPECT_EQ(s.next_ns, 6 * kMs);
  EXPECT_EQ(s.missed, 0u);
}

TEST(Deadline, EndingExactlyAtTheNextDeadlineIsNotAnOverrun) {
  const auto s = advanceDeadline(5 * kMs, 6 * kMs, kMs);
  EXPECT_EQ(s.next_ns, 6 * kMs);
  EXPECT_EQ(s.missed, 0u);
}

TEST(Deadline, OverrunSkipsPassedDeadlinesAndKeepsPhase) {
  // Body ran 2.5 periods: deadlines 6 and 7 ms passed; next is 8 ms, on the original grid.
  const auto s = advanceDeadline(5 * kMs, 7 * kMs + kMs / 2, kMs);
  EXPECT_EQ(s.missed, 2u);
  EXPECT_EQ(s.next_ns, 8 * kMs);
  // Just past the next deadline: one missed.
  const auto t = advanceDeadline(5 * kMs, 6 * kMs + 1, kMs);
  EXPECT_EQ(t.missed, 1u);
  EXPECT_EQ(t.next_ns, 7 * kMs);
}

TEST(Deadline, SeededRandomCasesKeepTheGridAndCountEveryPassedDeadline) {
  std::mt19937_64 rng(11);
  for (int k = 0; k < 10000; ++k) {
    const std::int64_t period = 1 + std::int64_t(rng() % 5000000), deadline = std::int64_t(rng() % (1ull << 40));
    const std::int64_t end = deadline + std::int64_t(rng() % (20 * std::uint64_t(period)));
    const auto s = advanceDeadline(deadline, end, period);
    SCOPED_TRACE("deadline " + std::to_string(deadline) + " end " + std::to_string(end) + " period " +
                 std::to_string(period));
    ASSERT_EQ((s.next_ns - deadline) % period, 0);
    ASSERT_GE(s.next_ns, end);                                   // never a deadline in the past
    ASSERT_LT(s.next_ns - period, std::max(end, deadline + 1));  // the one before it had passed
    ASSERT_EQ(std::int64_t(s.missed), (s.next_ns - deadline) / period - 1);
  }
}

// A clock whose sleeps wake late by a scripted amount and whose body time is scripted.
struct ScriptedClock {
  std::int64_t t = 0;
  std::vector<std::int64_t> wake_late;  // per sleep
  std::size_t sleeps = 0;
  std::int64_t now() { return t; }
  void sleepUntil(std::int64_t d) {
    if (d > t) t = d;
    if (sleeps < wake_late.size()) t += wake_late[sleeps];
    ++sleeps;
  }
};

TEST(Loop, CountsOverrunsAndRecordsLatenessOnAbsoluteDeadlines) {
  ScriptedClock clock;
  clock.wake_late = {0, 20000, 0, 0, 0, 0};
  std::vector<double> times;
  const std::vector<std::int64_t> work = {100000, 100000, 2500000, 100000, 100000, 100000};  // third tick overruns
  LoopStats stats;
  auto body = [&](std::uint64_t k, double t, double dt) {
    times.push_back(t);
    EXPECT_DOUBLE_EQ(dt, 1e-3);
    clock.t += work[k];
    return TickResult::Continue;
  };
  EXPECT_EQ(runDeadlineLoop(clock, kMs, 6, body, stats), LoopResult::TickLimit);
  EXPECT_EQ(stats.ticks, 6u);
  EXPECT_EQ(stats.overruns, 2u);  // tick 3 ended at 5.5 ms: deadlines 4 and 5 ms passed
  // Deadlines: 1, 2, 3, then 6, 7, 8 ms (phase kept).
  const std::vector<double> want = {1e-3, 2e-3, 3e-3, 6e-3, 7e-3, 8e-3};
  ASSERT_EQ(times.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(times[i], want[i], 1e-12);
  EXPECT_EQ(stats.lateness.count(), 6u);
  EXPECT_DOUBLE_EQ(stats.lateness.maxUs(), 20.0);
}

TEST(Loop, BodyStopAndStopFlagEndTheLoop) {
  SimClock clock;
  LoopStats stats;
  auto stopAt3 = [](std::uint64_t k, double, double) { return k == 3 ? TickResult::Stop : TickResult::Continue; };
  EXPECT_EQ(runDeadlineLoop(clock, kMs, 0, stopAt3, stats), LoopResult::BodyStopped);
  EXPECT_EQ(stats.ticks, 4u);
  EXPECT_EQ(clock.t_ns, 4 * kMs);  // simulated time jumps from deadline to deadline
  std::atomic<bool> stop{false};
  LoopStats s2;
  auto raise = [&](std::uint64_t k, double, double) {
    if (k == 9) stop = true;
    return TickResult::Continue;
  };
  EXPECT_EQ(runDeadlineLoop(clock, kMs, 1000, raise, s2, &stop), LoopResult::StopRequested);
  EXPECT_EQ(s2.ticks, 10u);
  EXPECT_EQ(s2.overruns, 0u);
}

TEST(Loop, RealClockRunsAtThePeriodWithoutDrift) {
  // Asserts ordering, not speed: 20 ticks of 1 ms cannot end before 20 ms have passed.
  MonotonicClock clock;
  LoopStats stats;
  const std::int64_t start = clock.now();
  runDeadlineLoop(
      clock, kMs, 20, [](std::uint64_t, double, double) { return TickResult::Continue; }, stats);
  EXPECT_GE(clock.now() - start, 20 * kMs);
  EXPECT_EQ(stats.ticks, 20u);
}

TEST(Histogram, PercentilesFromBinsAndOverflow) {
  LatenessHistogram h;
  EXPECT_EQ(h.percentileUs(0.99), 0.0);
  for (int i = 0; i < 98; ++i) h.record(10500);  // 10.5 µs → bin [10, 11)
  h.record(-5);                                  // early counts as 0
  h.record(5000000);                             // 5 ms: a log bin
  EXPECT_EQ(h.count(), 100u);
  EXPECT_DOUBLE_EQ(h.percentileUs(0.5), 11.0);
  EXPECT_DOUBLE_EQ(h.percentileUs(0.98), 11.0);
  EXPECT_DOUBLE_EQ(h.percentileUs(1.0), 5000.0);  // capped at the true maximum
  EXPECT_DOUBLE_EQ(h.maxUs(), 5000.0);
  LatenessHistogram g;
  g.record(1000);
  g.merge(h);
  EXPECT_EQ(g.count(), 101u);
  EXPECT_DOUBLE_EQ(g.maxUs(), 5000.0);
}

TEST(Histogram, BinsBeyondTwoMillisecondsAreWithinSixPercent) {
  // A 100 ms round trip (an impaired link) must not read as 128 ms.
  for (double ms : {2.0, 3.1, 50.0, 100.0, 128.0, 999.0, 20000.0}) {
    LatenessHistogram h;
    for (int i = 0; i < 10; ++i) h.record(std::int64_t(ms * 1e6));
    h.record(std::int64_t(40e9));  // a larger maximum, so the cap does not hide the bin edge
    const double p50 = h.percentileUs(0.5) / 1e3;
    EXPECT_GE(p50, ms) << ms;
    EXPECT_LE(p50, ms * 1.0626) << ms;
  }
}

// --- simulated device ---

TEST(SimDevice, RefusesCallsBeforeOpen) {
  SimulatedDevice d;
  Vec3 p;
  EXPECT_EQ(d.position(p), DeviceStatus::NotOpen);
  EXPECT_EQ(d.setForce(Vec3(1, 0, 0)), DeviceStatus::NotOpen);
  EXPECT_EQ(d.close(), DeviceStatus::NotOpen);
  EXPECT_EQ(d.open(), DeviceStatus::Ok);
  EXPECT_EQ(d.position(p), DeviceStatus::Ok);
}

TEST(SimDevice, ClampsForceAtItsLimitAndRefusesNaN) {
  SimulatedDevice d;
  d.open();
  EXPECT_EQ(d.setForce(Vec3(10, 0, 0)), DeviceStatus::Ok);
  EXPECT_NEAR(d.motorForce().norm(), d.capabilities().max_force, 1e-12);
  EXPECT_EQ(d.setForce(Vec3(NAN, 0, 0)), DeviceStatus::BadValue);
  EXPECT_EQ(d.motorForce().norm(), 0.0);
  d.setHandForce(Vec3(INFINITY, 0, 0));
  d.step(1e-3);
  Vec3 v;
  d.velocity(v);
  EXPECT_TRUE(v.allFinite());
  EXPECT_EQ(v.norm(), 0.0);
}

TEST(SimDevice, AcceleratesAsAPointMassAndFrictionOpposesMotion) {
  SimDeviceParams p;
  p.coulomb = 0;
  p.viscous = 0;
  SimulatedDevice d(p);
  d.open();
  d.setForce(Vec3(0.9, 0, 0));
  for (int k = 0; k < 20; ++k) d.step(1e-3);  // 20 ms, well inside the workspace
  Vec3 v;
  d.velocity(v);
  EXPECT_NEAR(v.x(), 0.9 / p.mass * 0.02, 1e-9);
  // With Coulomb friction a push below it does not move the stylus; one above it accelerates it
  // by what is left over.
  SimulatedDevice f;
  f.open();
  f.setHandForce(Vec3(0.2, 0, 0));
  for (int k = 0; k < 1000; ++k) f.step(1e-3);
  f.velocity(v);
  EXPECT_EQ(v.x(), 0.0);
  f.setHandForce(Vec3(0.5, 0, 0));
  for (int k = 0; k < 10; ++k) f.step(1e-3);
  f.velocity(v);
  EXPECT_NEAR(v.x(), (0.5 - 0.26) / SimDeviceParams{}.mass * 0.01, 1e-3);
}

TEST(SimDevice, WorkspaceWallsPushBackInside) {
  SimulatedDevice d;
  d.open();
  const Vec3 out = d.capabilities().workspace_hi + Vec3(0.01, 0, 0);
  d.place(Vec3(out.x(), 0, 0));
  for (int k = 0; k < 3000; ++k) d.step(1e-3);
  Vec3 p;
  d.position(p);
  EXPECT_LT(p.x(), d.capabilities().workspace_hi.x() + 1e-3);
  SimDeviceParams massless;
  massless.mass = 0;
  EXPECT_THROW(SimulatedDevice{massless}, std::invalid_argument);
}

// --- mapping ---

TEST(FaultDevice, FailsAsPlannedAtTheReadsNamedAndReturns) {
  SimulatedDevice sim;
  ASSERT_EQ(sim.open(), DeviceStatus::Ok);
  FaultInjectingDevice d(sim, FaultPlan::parse("fault@3,return@5,nan@6,range@7,motor@8,disconnect@9"));
  Vec3 p, v;
  const Vec3 at = (DeviceCapabilities{}.workspace_lo + DeviceCapabilities{}.workspace_hi) / 2;
  for (int read = 1; read <= 10; ++read) {
    SCOPED_TRACE(read);
    const DeviceStatus ps = d.position(p), vs = d.velocity(v);
    const DeviceStatus fs = d.setForce(Vec3(1, 0, 0));
    if (read < 3 || read == 5) {
      EXPECT_EQ(ps, DeviceStatus::Ok);
      EXPECT_EQ(vs, DeviceStatus::Ok);
      EXPECT_EQ(fs, DeviceStatus::Ok);
      EXPECT_TRUE(p.isApprox(at));
      EXPECT_EQ(sim.motorForce().x(), 1.0);
    } else if (read < 5) {
      EXPECT_EQ(ps, DeviceStatus::Fault);
      EXPECT_EQ(fs, DeviceStatus::Fault);
      EXPECT_EQ(sim.motorForce().norm(), 0.0);  // a faulted amplifier holds nothing
    } else if (read == 6) {
      EXPECT_EQ(ps, DeviceStatus::Ok);  // it lies
      EXPECT_FALSE(p.allFinite());
      EXPECT_FALSE(v.allFinite());
    } else if (read == 7) {
      EXPECT_EQ(ps, DeviceStatus::Ok);
      EXPECT_TRUE(p.isApprox(at + Vec3::Constant(1.0)));
    } else if (read == 8) {  // the encoders read well, the amplifier refuses
      EXPECT_EQ(ps, DeviceStatus::Ok);
      EXPECT_EQ(vs, DeviceStatus::Ok);
      EXPECT_TRUE(p.isApprox(at));
      EXPECT_EQ(fs, DeviceStatus::Fault);
      EXPECT_EQ(sim.motorForce().norm(), 0.0);
    } else {
      EXPECT_EQ(ps, DeviceStatus::Unavailable);
      EXPECT_EQ(vs, DeviceStatus::Unavailable);
      EXPECT_EQ(fs, DeviceStatus::Unavailable);
      EXPECT_EQ(sim.motorForce().norm(), 0.0);
    }
  }
  EXPECT_EQ(d.current(), DeviceFault::Disconnect);
}

TEST(FaultDevice, PlansAreParsedWholeAndBadOnesNamed) {
  const FaultPlan p = FaultPlan::parse("disconnect@2000,return@3500");
  EXPECT_EQ(p.count, 2);
  EXPECT_EQ(p.at(1999), DeviceFault::None);
  EXPECT_EQ(p.at(2000), DeviceFault::Disconnect);
  EXPECT_EQ(p.at(3499), DeviceFault::Disconnect);
  EXPECT_EQ(p.at(3500), DeviceFault::None);
  const char* nine = "fault@1,nan@2,range@3,return@4,fault@5,nan@6,range@7,return@8,fault@9";
  for (const char* bad : {"", "fault", "fault@", "fault@-1", "fault@1.5", "fault@99999999999999999999", "melt@3",
                          "fault@3,,nan@4", "fault@3,nan@3", nine}) {
    try {
      (void)FaultPlan::parse(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--device-faults item"), std::string::npos) << e.what();
    }
  }
}

TEST(Mapping, FitsTheSceneInTheWorkspaceAndRoundTrips) {
  DeviceCapabilities caps;
  const Vec3 lo(0, 0, 0), hi(1, 1, 0.5);
  const auto m = guidance::WorkspaceMapping::fit(lo, hi, 3, caps);
  for (const Vec3& q : {lo, hi, Vec3(0.3, 0.9, 0.1)}) {
    const Vec3 p = m.toDevice(q);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p[a], caps.workspace_lo[a] - 1e-12);
      EXPECT_LE(p[a], caps.workspace_hi[a] + 1e-12);
    }
    EXPECT_LT((m.toScene(p) - q).norm(), 1e-12);
  }
  EXPECT_NEAR(m.scale, 1.0 / 0.12, 1e-9);  // the y extent binds: 1 m into 0.12 m
  const auto m2 = guidance::WorkspaceMapping::fit(lo, Vec3(1, 1, 0), 2, caps);
  EXPECT_EQ(m2.toDevice(Vec3(0.5, 0.5, 0)).z(), 0.0);
  EXPECT_EQ(m2.forceToDevice(Vec3(1, 1, 1)).z(), 0.0);
  EXPECT_THROW(guidance::WorkspaceMapping::fit(lo, lo, 2, caps), std::invalid_argument);
}

TEST(Mapping, GainsAreCheckedAsTheHandFeelsThem) {
  DeviceCapabilities caps;
  const auto m = guidance::WorkspaceMapping::fit(Vec3(0, 0, 0), Vec3(1, 1, 0), 2, caps);
  guidance::GuidanceGains felt;  // defaults: within the device in device units
  const auto scene = guidance::gainsInScene(felt, m);
  EXPECT_NEAR(scene.k_c * m.scale, felt.k_c, 1e-9);
  guidance::GuidanceRenderer r;
  EXPECT_NO_THROW(r.configure(caps, scene, 0.5, m));
  // The same numbers taken as scene gains are 8.3 times stiffer at the hand: refused.
  EXPECT_THROW(r.configure(caps, felt, 0.5, m), std::invalid_argument);
}

// --- operator ---

namespace {
struct OperatorRun {
  std::vector<Vec3> forces;
  Vec3 end = Vec3::Zero();
};
OperatorRun drive(SimulatedOperator& op, const guidance::WorkspaceMapping& m, const Scene& s, std::uint64_t seed,
                  int ticks) {
  SimulatedDevice d;
  d.addMass(op.params().mass);
  d.open();
  d.place(m.toDevice(s.init));
  op.reset(seed);
  OperatorRun r;
  for (int k = 0; k < ticks; ++k) {
    Vec3 p, v;
    d.position(p);
    d.velocity(v);
    const Vec3 f = op.handForce(1e-3, p, v, Vec3::Zero(), false);
    r.forces.push_back(f);
    d.setHandForce(f);
    d.step(1e-3);
  }
  d.position(r.end);
  return r;
}
}  // namespace

TEST(Operator, SameSeedSameHandDifferentSeedDifferentHand) {
  const Scene s = loadScene(kScenes + "/maze2d.xml");
  const auto m = guidance::WorkspaceMapping::fit(s.lo, s.hi, s.dim, DeviceCapabilities{});
  SimulatedOperator op(s, m);
  const auto a = drive(op, m, s, 42, 3000), b = drive(op, m, s, 42, 3000), c = drive(op, m, s, 43, 3000);
  ASSERT_EQ(a.forces.size(), b.forces.size());
  for (std::size_t k = 0; k < a.forces.size(); ++k) ASSERT_EQ(a.forces[k], b.forces[k]) << "tick " << k;
  double diff = 0;
  for (std::size_t k = 0; k < a.forces.size(); ++k) diff = std::max(diff, (a.forces[k] - c.forces[k]).norm());
  EXPECT_GT(diff, 1e-3);
  // A second operator built the same way behaves the same (nothing hidden in global state).
  SimulatedOperator op2(s, m);
  const auto a2 = drive(op2, m, s, 42, 3000);
  EXPECT_EQ(a2.end, a.end);
}

TEST(Operator, RouteStaysInFreeSpaceAndMovesTheHandTowardsTheGoal) {
  const Scene s = loadScene(kScenes + "/maze2d.xml");
  const auto m = guidance::WorkspaceMapping::fit(s.lo, s.hi, s.dim, DeviceCapabilities{});
  SimulatedOperator op(s, m);
  ASSERT_TRUE(op.routeFound());
  CollisionChecker check(s);
  for (const Vec3& q : op.routeScene()) EXPECT_FALSE(check.inCollision(q)) << q.transpose();
  // After 60 s unguided the hand has arrived.
  const auto r = drive(op, m, s, 1, 60000);
  EXPECT_LT((m.toScene(r.end) - s.goal).head(2).norm(), 0.02);
}

// Guidance may carry the hand round a corner into a passage 2 mm wider than the robot ahead of
// the person's target. Pulled back at a target behind the corner, the hand would cut the corner
// into the wall: the person sees the wall between and goes on from where the robot is.
TEST(Operator, ATargetBehindACornerTheHandWasCarriedRoundStartsAgainAtTheRobot) {
  const Scene s = parseScene(R"(<scene name='corner' dim='2'><bounds min='0 0' max='1 1' z='0'/>
    <robot><cylinder radius='0.02' length='0.05'/></robot>
    <obstacle><box size='0.2 0.5 0.2' xyz='0.1 0.5 0'/></obstacle>
    <obstacle><box size='0.748 0.229 0.2' xyz='0.626 0.3645 0'/></obstacle>
    <obstacle><box size='0.548 0.229 0.2' xyz='0.474 0.6355 0'/></obstacle>
    <obstacle><box size='0.2 0.271 0.2' xyz='0.9 0.6145 0'/></obstacle>
    <query init='0.5 0.1' goal='0.5 0.9'/><planner max-depth='10'/></scene>)",
                             "corner");
  const auto m = guidance::WorkspaceMapping::fit(s.lo, s.hi, s.dim, DeviceCapabilities{});
  OperatorParams p;
  p.noise_base = 0;
  p.noise_per_speed = 0;
  SimulatedOperator op(s, m, p);
  ASSERT_TRUE(op.routeFound());
  CollisionChecker check(s);
  const Vec3 hand(0.26, 0.5, 0), behind(0.2413, 0.4959, 0);  // in the strip; on the arc round its corner
  ASSERT_FALSE(check.inCollision(hand));
  ASSERT_FALSE(check.inCollision(behind));
  ASSERT_TRUE(check.inCollision(0.5 * (hand + behind))) << "the corner is not between them";
  op.resume(m.toDevice(behind), 3);
  const Vec3 f = op.handForce(1e-3, m.toDevice(hand), Vec3::Zero(), Vec3::Zero(), false);
  EXPECT_LE(f.dot(m.toDevice(behind) - m.toDevice(hand)), 0) << "pulled back round the corner: " << f.transpose();
  EXPECT_LT((m.toScene(op.target()) - hand).norm(), 1e-3) << m.toScene(op.target()).transpose();
  // And on from there along the strip, never into its walls.
  for (int k = 0; k < 300; ++k) {
    op.handForce(1e-3, m.toDevice(hand), Vec3::Zero(), Vec3::Zero(), false);
    ASSERT_FALSE(check.inCollision(m.toScene(op.target())))
        << "tick " << k << ": " << m.toScene(op.target()).transpose();
  }
  EXPECT_GT(m.toScene(op.target()).x(), hand.x() + 1e-3);
}

TEST(Operator, HandYieldsToAnExternalForceAsAnImpedance) {
  // At the goal the intention rests; a steady push displaces the stylus by about F / K.
  const Scene s = loadScene(kScenes + "/corridor2d.xml");
  const auto m = guidance::WorkspaceMapping::fit(s.lo, s.hi, s.dim, DeviceCapabilities{});
  OperatorParams p;
  p.noise_base = 0;
  p.noise_per_speed = 0;
  Scene atGoal = s;
  atGoal.init = s.goal;
  SimulatedOperator op(atGoal, m, p);
  SimulatedDevice d;
  d.addMass(p.mass);
  d.open();
  d.place(m.toDevice(s.goal));
  op.reset(1);
  const Vec3 push(0.0, 1.0, 0.0);
  d.setForce(push);
  for (int k = 0; k < 5000; ++k) {
    Vec3 pos, v;
    d.position(pos);
    d.velocity(v);
    d.setHandForce(op.handForce(1e-3, pos, v, push, false));
    d.step(1e-3);
  }
  Vec3 pos;
  d.position(pos);
  const double offset = (pos - m.toDevice(s.goal)).y();
  // F / K = 4 mm, less what Coulomb friction holds (up to 0.26 N / K = 1 mm).
  EXPECT_GT(offset, (1.0 - 0.26) / p.stiffness - 1e-4);
  EXPECT_LT(offset, (1.0 + 0.26) / p.stiffness + 1e-4);
}

TEST(Operator, RejectsBadParametersByName) {
  const Scene s = loadScene(kScenes + "/corridor2d.xml");
  const auto m = guidance::WorkspaceMapping::fit(s.lo, s.hi, s.dim, DeviceCapabilities{});
  OperatorParams p;
  p.stiffness = -1;
  try {
    SimulatedOperator op(s, m, p);
    FAIL() << "accepted a negative stiffness";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stiffness"), std::string::npos);
  }
}

TEST(Operator, ParameterFilesAreCheckedWithFileLineAndField) {
  const std::string good = test::writeFile("op_good.yaml", "steering_tau: 0.2\nwall_aversion: 1\n");
  const OperatorParams p = OperatorParams::load(good, OperatorParams{});
  EXPECT_EQ(p.steering_tau, 0.2);
  EXPECT_EQ(p.wall_aversion, 1.0);
  EXPECT_EQ(p.stiffness, OperatorParams{}.stiffness);  // what the file does not name stays
  auto message = [](const std::string& text) { return loadMessage("op_bad.yaml", text); };
  EXPECT_NE(message("lead: 0.004\nwindow: 3\n").find("op_bad.yaml:2: unknown operator parameter 'window'"),
            std::string::npos);
  EXPECT_NE(message("steering_tau: fast\n").find("op_bad.yaml:1: steering_tau: expected a number"), std::string::npos);
  EXPECT_NE(message("stiffness: -5\n").find("op_bad.yaml:1:"), std::string::npos);
  EXPECT_NE(message("[1, 2]\n").find("expected a map"), std::string::npos);
}

// A file is judged whole: fields that only fit together once all are read (min_speed ≤ max_speed)
// pass in either order; the conflict, when there is one, names the later of the two lines.
TEST(Operator, ParameterFilesAreJudgedWholeWhateverTheFieldOrder) {
  auto load = [](const std::string& text) {
    return OperatorParams::load(test::writeFile("op_order.yaml", text), OperatorParams{});
  };
  for (const char* text : {"min_speed: 0.1\nmax_speed: 0.2\n", "max_speed: 0.2\nmin_speed: 0.1\n"}) {
    const OperatorParams p = load(text);
    EXPECT_EQ(p.min_speed, 0.1) << text;
    EXPECT_EQ(p.max_speed, 0.2) << text;
  }
  auto message = [](const std::string& text) { return loadMessage("op_order.yaml", text); };
  EXPECT_NE(message("min_speed: 0.1\n").find("op_order.yaml:1: operator: min_speed must not exceed max_speed"),
            std::string::npos);
  EXPECT_NE(message("lead: 0.01\nmax_speed: 0.001\n").find("op_order.yaml:2: operator: min_speed must not exceed"),
            std::string::npos);
  EXPECT_NE(message("min_speed: 0.3\nlead: 0.01\nmax_speed: 0.2\n").find("op_order.yaml:3:"), std::string::npos);
  // A field out of its own range is named at its line, wherever the relation stands.
  EXPECT_NE(message("min_speed: 0.5\ndamping: -1\n").find("op_order.yaml:2: operator: damping must be >= 0"),
            std::string::npos);
}

// Found by tests/fuzz/fuzz_yaml: a key that is not a name escaped as YAML::TypedBadConversion, and a
// grid beyond int's range (or NaN) was converted with undefined behaviour. Both are InputErrors now.
TEST(Operator, ParameterFilesWithOddKeysOrHugeGridsAreInputErrors) {
  auto message = [](const std::string& text) { return loadMessage("op_odd.yaml", text); };
  for (const char* text : {"? :\n", "[1]: 2\n", "? {a: 1}\n: 2\n", "lead: 0.004\n{x: 1}: 2\n"})
    EXPECT_NE(message(text).find("expected a setting name as each key"), std::string::npos) << text;
  EXPECT_NE(message("lead: 0.004\n[1]: 2\n").find("op_odd.yaml:2:"), std::string::npos);
  // Not integers: refused as such (a count is never cut from a real); huge integers by their range.
  for (const char* text : {"grid_2d: 1e300\n", "grid_3d: .nan\n", "grid_2d: -1e12\n", "grid_3d: .inf\n"})
    EXPECT_NE(message(text).find("op_odd.yaml:1: grid_"), std::string::npos) << text;
  for (const char* text : {"grid_2d: -1000000000000\n", "grid_3d: 99999999\n"})
    EXPECT_NE(message(text).find("op_odd.yaml:1: operator: grid_"), std::string::npos) << text;
  EXPECT_NE(message("grid_2d: 99999999999999999999999\n")
                .find("op_odd.yaml:1: grid_2d: 99999999999999999999999 is out of range"),
            std::string::npos);
}

// yaml-cpp keeps both entries of a key given twice (a lookup sees the first); a count given as
// 4.9 was cut to 4. Both are refused with file, line and field.
TEST(Operator, ParameterFilesRefuseDuplicateKeysAndFractionalCounts) {
  auto message = [](const std::string& text) { return loadMessage("op_strict.yaml", text); };
  EXPECT_NE(message("lead: 0.004\nmargin: 0.5\nlead: 0.005\n")
                .find("op_strict.yaml:3: duplicate key 'lead' (first given at line 1)"),
            std::string::npos);
  EXPECT_NE(message("lead: 0.004\n'lead': 0.005\n").find("op_strict.yaml:2: duplicate key 'lead'"), std::string::npos);
  EXPECT_NE(message("margin: 0.5\ngrid_2d: 64.9\n").find("op_strict.yaml:2: grid_2d: expected an integer, not '64.9'"),
            std::string::npos);
  for (const char* text : {"grid_3d: 32.0\n", "grid_3d: 3e1\n", "grid_3d: 0x20\n", "grid_3d: +-32\n", "grid_3d: ''\n"})
    EXPECT_NE(message(text).find("op_strict.yaml:1: grid_3d: expected "), std::string::npos) << text << message(text);
  EXPECT_EQ(OperatorParams::load(test::writeFile("op_ints.yaml", "grid_2d: +64\ngrid_3d: \"32\"\n"), {}).grid_2d, 64);
  EXPECT_EQ(message("grid_3d: 32\nlead: 0.004\n"), "accepted");
}
