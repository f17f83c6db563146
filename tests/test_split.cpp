// The split system over real transports on loopback, UDP and Cyclone DDS alike (every test runs
// over both): ariadne-server and ariadne-client as processes, and a scripted peer (this test)
// that speaks the protocol to the server through the same transport interface to attack it.
// DDS is confined to loopback with multicast off (configs/dds/loopback.xml), on a domain of its
// own per test process; every test has its own key, so tests running at once cannot talk.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "ariadne/planner/planner.h"
#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/wire/channel_codec.h"
#include "ariadne/wire/convert.h"
#include "ariadne/wire/dds_transport.h"
#include "ariadne/wire/link.h"
#include "ariadne/wire/udp_transport.h"
#include "split_support.h"

using namespace ariadne;
using namespace ariadne::test;

class SplitSystem : public ::testing::TestWithParam<const char*> {
 protected:
  std::string transport() const { return GetParam(); }
};

TEST_P(SplitSystem, MazeCompletedByTheSimulatedOperatorWithoutCollisions) {
  Server s(transport(), "maze");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("maze");
  auto c = client(s, "maze", {"--until-goal", "--seconds", "60", "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  EXPECT_GT(j["channel_updates"].get<int>(), 5);
  EXPECT_GT(j["loop"]["ticks"].get<int>(), 1000);
  EXPECT_GT(j["link"]["received"].get<int>(), 100);
  EXPECT_GT(j["link"]["rtt_p50_us"].get<double>(), 0.0);
  EXPECT_EQ(j["watchdog"]["fades"], 0);
  // Prefetch: the loop almost never finds the user outside its cached window.
  EXPECT_LT(j["loop"]["out_of_window_ticks"].get<double>(), 0.01 * j["loop"]["guided_ticks"].get<double>())
      << j.dump(2);
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0);
  EXPECT_NE(s.proc->output().find("stopped: sessions 1"), std::string::npos) << s.proc->output();
}

// Deadband pose coding (docs/protocol.md, "Pose coding"): the same maze run with at most a fifth
// of the poses the 250 Hz rate would send, every pose held counted, and the goal reached.
TEST_P(SplitSystem, DeadbandPoseCodingSendsAtMostAFifthOfThePosesAndCompletes) {
  Server s(transport(), "deadband");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("deadband");
  auto c = client(s, "deadband", {"--until-goal", "--seconds", "60", "--pose-coding", "deadband", "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  const auto& l = j["link"];
  const double offered = j["loop"]["ticks"].get<double>() / 4;  // one pose offered every 4 ms
  EXPECT_LE(l["poses_sent"].get<double>(), 0.2 * offered) << l.dump(2);
  EXPECT_GE(l["poses_sent"].get<double>() + l["poses_suppressed"].get<double>(), 0.95 * offered) << l.dump(2);
  EXPECT_EQ(l["pose_coding"]["mode"], "deadband") << l.dump(2);
  EXPECT_GT(l["pose_coding"]["sent_for"]["keepalive"].get<int>(), 0) << l.dump(2);
  EXPECT_GT(j["channel_updates"].get<int>(), 5) << j.dump(2);
}

// Unguided, the simulated person walks into the maze's walls: with contact on the proxy holds the
// robot on the free side and the hand feels the walls (the only force method none renders);
// the device never goes far beyond the proxy.
TEST_P(SplitSystem, WithContactTheWallsHoldTheUnguidedRobotAndTheHandFeelsThem) {
  Server s(transport(), "contact");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("contact");
  auto argv = clientArgs(s,
                         {"--method", "none", "--contact", "on", "--until-goal", "--seconds", "60", "--json", report});
  argv[4] = kConfigs + "/operators/hurried.yaml";  // grazes the corners: the hand meets the walls
  Process c(argv, (tempDir() / ("client-" + s.transport + "-contact.log")).string());
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_TRUE(j["contact"].get<bool>());
  EXPECT_GE(j["collisions"].get<int>(), 1) << "the unguided run touched no wall: the test saw no contact";
  EXPECT_GT(j["peak_force_n"].get<double>(), 0.1) << "method none with contact: only walls push, and none did";
  EXPECT_GT(j["max_penetration_m"].get<double>(), 0.0);
  EXPECT_LT(j["max_penetration_m"].get<double>(), 0.02) << j.dump(2);
}

TEST_P(SplitSystem, SessionsAtOnceEachWithItsOwnMethod) {
  Server s(transport(), "three");
  ASSERT_TRUE(s.up) << s.proc->output();
  std::vector<std::string> methods = {"balls", "path", "none"};
  std::vector<std::unique_ptr<test::Process>> clients;
  for (const auto& m : methods) {
    const std::string report = reportPath(m);
    clients.push_back(std::make_unique<test::Process>(
        // Method none without contact: no guidance, no walls, so no force at all.
        clientArgs(s, {"--method", m, "--until-goal", "--seconds", "60", "--json", report, "--contact",
                       m == "none" ? "off" : "on"}),
        (test::tempDir() / ("client-" + transport() + "-three-" + m + ".log")).string()));
  }
  for (std::size_t k = 0; k < methods.size(); ++k) {
    ASSERT_EQ(clients[k]->wait(90), 0) << clients[k]->output();
    const auto j = readJson(reportPath(methods[k]));
    EXPECT_TRUE(j["completed"].get<bool>()) << methods[k] << j.dump(2);
    EXPECT_EQ(j["method"], methods[k]);
    if (methods[k] == "none") EXPECT_EQ(j["peak_force_n"].get<double>(), 0.0);  // no guidance, no force
    else EXPECT_GT(j["peak_force_n"].get<double>(), 0.1) << methods[k];         // guided over the link
  }
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0);
  // Three sessions ran to their end. (A client whose Hello is answered late says Hello again, and
  // the server then reopens its session: under a sanitizer "sessions 4" happens, rightly.)
  const std::string out = s.proc->output();
  int byes = 0;
  for (auto at = out.find("closed: bye"); at != std::string::npos; at = out.find("closed: bye", at + 1)) ++byes;
  EXPECT_EQ(byes, 3) << out;
}

TEST_P(SplitSystem, GoalChangeMidRunReachesTheClientWhichCompletesThere) {
  // Both sides --insecure here, so that mode runs end to end too.
  Server s(transport(), "goal", 0, "maze2d.xml", true);
  ASSERT_TRUE(s.up) << s.proc->output();
  EXPECT_NE(s.proc->output().find("not authenticated"), std::string::npos);
  const std::string report = reportPath("goal");
  auto c = client(s, "goal", {"--until-goal", "--seconds", "60", "--goal-at", "1.5:0.05,0.95", "--json", report}, true);
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  // The top-left corner: another branch of the maze than the shipped goal's.
  EXPECT_NEAR(j["goal"][0].get<double>(), 0.05, 1e-9);
  EXPECT_NEAR(j["goal"][1].get<double>(), 0.95, 1e-9);
  EXPECT_LT(std::hypot(j["end"][0].get<double>() - 0.05, j["end"][1].get<double>() - 0.95), 0.011);
  EXPECT_NE(s.proc->output().find("new goal (0.05, 0.95"), std::string::npos) << s.proc->output();
}

// The person re-plans for every new goal (0.11–0.14 s on hole3d here, seconds under TSan). That
// work once ran on the client's network thread: no datagram was read meanwhile, and the watchdog
// faded the guidance at each goal change (3 fades and a 0.11–0.14 s silence in this test on this
// machine). It has its own thread now; the link never goes quiet. (A machine fast enough to
// re-plan in under 0.1 s would not have shown the old fault here.)
TEST_P(SplitSystem, GoalChangesInThreeDimensionsNeverStallTheLink) {
  Server s(transport(), "goals3d", 0, "hole3d.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("goals3d");
  auto c = client(s, "goals3d",
                  {"--seconds", "8", "--link-timeout", "0.1", "--goal-at", "1.5:0.2,0.2,0.15", "--goal-at",
                   "3:0.8,0.8,0.85", "--goal-at", "4.5:0.2,0.2,0.15", "--json", report});
  ASSERT_EQ(c.wait(60), 0) << c.output();
  const auto j = readJson(report);
  // The loop took the person's new worlds: all three, or (re-plans slower than the 1.5 s between
  // goals, under a sanitizer) the first and the newest request.
  EXPECT_GE(j["world_updates"].get<int>(), 2) << j.dump(2);
  EXPECT_LE(j["world_updates"].get<int>(), 3) << j.dump(2);
  EXPECT_GE(j["model_epochs"].get<int>(), 4) << j.dump(2);
  EXPECT_EQ(j["watchdog"]["fades"].get<int>(), 0) << j.dump(2);
  EXPECT_LT(j["link"]["longest_silence_s"].get<double>(), 0.1) << j.dump(2);
  EXPECT_EQ(j["collisions"].get<int>(), 0) << j.dump(2);
}

// SE3 by orientation slices: the simulated hand turns the upright peg 8° about the vertical (its
// long axis) on the way; the gimbal senses it, the poses carry it, the server re-plans the slice
// warm in 2° steps and pushes a new epoch each time, the client's contact world follows the
// window's slice, and the peg still goes through its hole without touching its rim. (At depth 6
// peg_se3 has a path within about 9° of upright only: beyond, the C-free column in the hole is
// narrower than any aligned cell; docs/results.md.)
TEST_P(SplitSystem, APegTurnedOnTheWayHasItsSliceReplannedAndStillPassesItsHole) {
  const std::string cfg = writeFile(testName() + "-server.yaml", "slice_step_deg: 2\n");
  Server s(transport(), "turn", 0, "peg_se3.xml", false, {"--config", cfg});
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("turn");
  const std::string turning = writeFile(testName() + "-turning.yaml",
                                        "steering_tau: 0.2\nwall_aversion: 1.0\n"
                                        "turn_at_s: 0.5\nturn_s: 1.0\nturn_yaw_deg: 8\n");
  auto argv = clientArgs(s, {"--device-options", "gimbal", "--until-goal", "--seconds", "60", "--json", report});
  std::replace(argv.begin(), argv.end(), kConfigs + "/operators/careful.yaml", turning);
  Process c(argv, (tempDir() / ("client-" + s.transport + "-turn.log")).string());
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"].get<int>(), 0) << j.dump(2);
  EXPECT_TRUE(j["orientation"]["sensed"].get<bool>()) << j.dump(2);
  EXPECT_NEAR(j["orientation"]["max_turn_deg"].get<double>(), 8, 0.05) << j.dump(2);
  // The init slice and the re-planned ones (8° in 2° steps: up to four, at least two).
  EXPECT_GE(j["orientation"]["slices"].get<int>(), 3) << j.dump(2);
  EXPECT_GE(j["model_epochs"].get<int>(), 3) << j.dump(2);
  // The contact world rebuilt at a new slice: taken by the loop in the plain build; under a
  // sanitizer the person's 3-D map takes seconds, and it may finish after the goal.
  EXPECT_GE(j["worlds_built"].get<int>(), 1) << j.dump(2);
  // The loop never waits: the link never goes quiet, and the hand is outside the cached cells
  // for at most a few ticks where one slice's window replaces another's (4 in one of 20 runs
  // with another test beside it, 0 in the rest).
  EXPECT_LT(j["loop"]["out_of_window_ticks"].get<int>(), 50) << j.dump(2);
  // 7 ms in the plain build. Under a sanitizer on 2 cores the person's 3-D map at the new slice
  // (the world thread) starves the client's network thread for up to 0.5 s, as in the 3-D goal
  // change test, which the sanitizer steps leave out; this one they run, with that bound.
  EXPECT_LT(j["link"]["longest_silence_s"].get<double>(), kSanitized ? 1.0 : 0.25) << j.dump(2);
  EXPECT_FALSE(s.proc->waitFor("slice re-planned warm at rpy", 5).empty()) << s.proc->output();
  EXPECT_EQ(s.proc->output().find("re-planned cold"), std::string::npos) << s.proc->output();  // its own plan
  EXPECT_EQ(s.proc->output().find("no path at this orientation"), std::string::npos) << s.proc->output();
  EXPECT_NE(c.output().find("the contact world is rebuilt"), std::string::npos) << c.output();
}

// SE2 over the link: the stylus's yaw turns the bar, the poses carry its heading, the windows
// the plan's heading cut; the client's world is rebuilt at that cut, the torque turns the bar
// through the doorway and back, and it passes without touching a jamb. The bar starts and ends at
// −π/2 (doorway_se2 turned over), below the plan's cut: the person's map is unrolled a turn from
// the mapping's zero, and the hand once spun the stylus 1,554° round there, never arriving. It
// starts near the wall, where it cannot turn round: a contact proxy started a turn from the
// device once held it 0.63 m (of arc) back, against the wall.
TEST_P(SplitSystem, ABarTurnedByTheStylusIsGuidedThroughItsDoorway) {
  std::ifstream in(kScenes + "/doorway_se2.xml");
  std::string xml((std::istreambuf_iterator<char>(in)), {});
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"\"doorway_se2\"", "\"doorway_down_se2\""},
                                 {"init=\"0.25 0.5 1.570796\" goal=\"0.75 0.5 1.570796\"",
                                  "init=\"0.36 0.5 -1.570796\" goal=\"0.75 0.5 -1.570796\""}}) {
    ASSERT_NE(xml.find(from), std::string::npos) << from;
    xml.replace(xml.find(from), from.size(), to);
  }
  Server s(transport(), "se2", 0, writeFile("doorway_down_se2.xml", xml));
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("se2");
  auto c = client(s, "se2", {"--device-options", "turning", "--until-goal", "--seconds", "60", "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"].get<int>(), 0) << j.dump(2);
  EXPECT_LT(j["max_penetration_m"].get<double>(), 0.005) << j.dump(2);
  EXPECT_TRUE(j["orientation"]["sensed"].get<bool>()) << j.dump(2);
  EXPECT_TRUE(j["orientation"]["torque"].get<bool>()) << j.dump(2);
  // From −π/2 to within 40° of the wall's normal and back: at least 50° of stylus.
  EXPECT_GT(j["orientation"]["max_turn_deg"].get<double>(), 50) << j.dump(2);
  EXPECT_LT(j["orientation"]["max_turn_deg"].get<double>(), 120) << j.dump(2);  // never round
  EXPECT_NEAR(j["end"][2].get<double>(), -1.570796, 0.2) << j.dump(2);          // the goal's heading, radians
  // 0 in the plain build alone. The person's map at the plan's cut (the world thread) can starve
  // the network thread: beside another process test on 2 cores (scripts/test.sh) the hand ran
  // past its window for 85 ticks over DDS, under ASan for 58. A quarter second, as the silence.
  EXPECT_LT(j["loop"]["out_of_window_ticks"].get<int>(), kSanitized ? 500 : 250) << j.dump(2);
  EXPECT_LT(j["link"]["longest_silence_s"].get<double>(), kSanitized ? 1.0 : 0.25) << j.dump(2);
  EXPECT_NE(c.output().find("heading cut now at"), std::string::npos) << c.output();
}

// The same on a turning axis with no motor: the heading to turn to is shown (the view's
// target_heading), and the simulated person turns the stylus to it. Above the transport: UDP only.
TEST_P(SplitSystem, ABarOnADeviceWithoutTorqueIsShownTheHeadingAndPassesItsDoorway) {
  if (transport() == "dds") GTEST_SKIP() << "the shown heading is the client's alone; the UDP run covers it";
  Server s(transport(), "se2-shown", 0, "doorway_se2.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("se2-shown");
  auto c = client(s, "se2-shown",
                  {"--device-options", "turning,no-torque", "--until-goal", "--seconds", "60", "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  // A shown heading suggests the turn and a torque guides it: in the experiment without torque a
  // path trial in 20 grazed a jamb, and here the careful person grazed one in some runs.
  EXPECT_LE(j["collisions"].get<int>(), 1) << j.dump(2);
  EXPECT_FALSE(j["orientation"]["torque"].get<bool>()) << j.dump(2);
  EXPECT_GT(j["orientation"]["max_turn_deg"].get<double>(), 50) << j.dump(2);
  EXPECT_NEAR(j["end"][2].get<double>(), 1.570796, 0.2) << j.dump(2);
}

TEST_P(SplitSystem, ObstacleMovedMidRunReachesTheClientsWorldAndItCompletes) {
  Server s(transport(), "obstacle-run", 0, "corridor2d.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("obstacle-run");
  // The left block goes up out of the band at 1 s: a shorter way opens left of the corridor.
  auto c = client(s, "obstacle-run",
                  {"--until-goal", "--seconds", "60", "--obstacle-at", "1:0:0.2325,0.8", "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_GE(j["model_epochs"].get<int>(), 2) << j.dump(2);   // the server replanned
  EXPECT_GE(j["world_updates"].get<int>(), 1) << j.dump(2);  // and the client's own world followed
  EXPECT_NE(c.output().find("1 obstacle(s) moved"), std::string::npos) << c.output();
  EXPECT_FALSE(s.proc->waitFor("obstacle 0 moves to (0.2325, 0.8", 5).empty()) << s.proc->output();
}

TEST_P(SplitSystem, KilledServerFadesTheForceAndAServerComingBackResumesGuidance) {
  // A port below the ephemeral range (32768+), so that no other test's server can be handed it
  // while this one is down.
  const int fixed = 20000 + int(getpid() % 10000);
  Server a(transport(), "kill-a", fixed);
  ASSERT_TRUE(a.up) << a.proc->output();
  const std::string report = reportPath("kill");
  auto c = client(a, "kill",
                  {"--until-goal", "--seconds", "60", "--fade", "0.3", "--link-timeout", "0.1", "--json", report});
  ASSERT_FALSE(c.waitFor("session 1", 10).empty()) << c.output();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  a.proc->signal(SIGKILL);
  a.proc->wait(5);
  ASSERT_FALSE(c.waitFor("link lost", 5).empty()) << c.output();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  Server b(transport(), "kill-b", fixed);  // the same port, or the same scene on the domain
  ASSERT_TRUE(b.up) << b.proc->output();
  if (transport() == "udp") {
    ASSERT_EQ(b.port, a.port);
  }
  ASSERT_FALSE(c.waitFor("link back", 10).empty()) << c.output();
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_GE(j["watchdog"]["fades"].get<int>(), 1) << j.dump(2);
  EXPECT_EQ(j["watchdog"]["min_gain"].get<double>(), 0.0);  // faded all the way
  // Within the configured time, ending on the first tick past it (however late the loop ran).
  EXPECT_LE(j["watchdog"]["longest_fade_s"].get<double>(), 0.3 + longestTickGapS(j) + 0.002) << j["loop"].dump(2);
  EXPECT_GE(j["link"]["reconnects"].get<int>(), 1);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
}

// The shared exit codes: with --until-goal, a run that ends (here at --seconds) short of the
// goal did not do what was asked: exit 3, its report still written and saying so.
TEST_P(SplitSystem, UntilGoalNotReachedInTimeIsExitThree) {
  Server s(transport(), "short");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("short");
  auto c = client(s, "short", {"--until-goal", "--seconds", "1", "--json", report});
  EXPECT_EQ(c.wait(30), 3) << c.output();
  EXPECT_FALSE(readJson(report)["completed"].get<bool>());
}

// --trace: the run as CSV at its rate, written off the loop. Rows about rate × time, time rising,
// every value finite, the last row at the goal, and the report counting the same rows.
TEST(SplitSystemTrace, TheTraceRecordsTheRunAtItsRate) {
  Server s("udp", "trace");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("trace"), trace = reportPath("trace-csv");
  auto c = client(s, "trace",
                  {"--until-goal", "--seconds", "60", "--json", report, "--trace", trace, "--trace-rate", "50"});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  std::ifstream in(trace);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line.rfind("t_s,device_x,device_y,device_z,proxy_x,proxy_y,proxy_z,force_x", 0), 0u) << line;
  std::size_t rows = 0;
  std::size_t goal_rows = 0;  // rows where F_g leads on
  double last_t = -1, x = 0, y = 0;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(row, cell, ',')) cells.push_back(cell);
    ASSERT_EQ(cells.size(), 35u) << line;
    for (int k = 0; k < 17; ++k) ASSERT_TRUE(std::isfinite(std::stod(cells[std::size_t(k)]))) << line;
    // The method's force by the paper's terms (goal, channel, repulsion, damping) and the wall's
    // part: they sum to it (each printed to 0.1 mN).
    for (std::size_t a = 0; a < 3; ++a) {
      double sum = 0;
      for (std::size_t part = 0; part < 5; ++part) sum += std::stod(cells[20 + 3 * part + a]);
      ASSERT_NEAR(sum, std::stod(cells[10 + a]), 4e-4) << "axis " << a << ": " << line;
    }
    goal_rows += std::stod(cells[20]) != 0 || std::stod(cells[21]) != 0;
    const double t = std::stod(cells[0]);
    EXPECT_GT(t, last_t) << line;
    last_t = t;
    x = std::stod(cells[4]);
    y = std::stod(cells[5]);
    ++rows;
  }
  const double time = j["time_s"].get<double>();
  EXPECT_EQ(j["trace"]["rows"].get<std::size_t>(), rows);
  EXPECT_GT(double(rows), 0.8 * 50 * time) << "a " << time << " s run";
  EXPECT_LT(double(rows), 1.2 * 50 * time + 2) << "a " << time << " s run";
  EXPECT_GT(goal_rows, rows / 2) << "F_g led on in only " << goal_rows << " of " << rows << " rows";
  EXPECT_LT(std::hypot(x - j["goal"][0].get<double>(), y - j["goal"][1].get<double>()), 0.05)
      << "the last row is not at the goal";
}

TEST_P(SplitSystem, VersionMismatchIsRefusedWithAClearError) {
  Server s(transport(), "version");
  ASSERT_TRUE(s.up) << s.proc->output();
  // The version before this one (no orientation on the wire) and one from the future.
  for (const std::uint32_t v : {wire::kProtocolVersion - 1, 99u}) {
    const std::string said = std::to_string(v);
    auto c = client(s, "version-" + said, {"--protocol-version", said});
    EXPECT_EQ(c.wait(20), 2) << c.output();
    EXPECT_NE(c.output().find("protocol version " + said + " is not this server's version " +
                              std::to_string(wire::kProtocolVersion)),
              std::string::npos)
        << c.output();
  }
  EXPECT_FALSE(s.proc->waitFor("refused", 5).empty()) << s.proc->output();
}

TEST_P(SplitSystem, BothSidesRefuseToStartWithoutAKeyUnlessInsecure) {
  auto r = test::run(kBin + "/ariadne-server --scene " + kScenes + "/maze2d.xml --transport " + transport());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--insecure"), std::string::npos) << r.out;
  r = test::run(kBin + "/ariadne-client --device sim --server 127.0.0.1:9 --transport " + transport() +
                " --scene-name maze2d");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--insecure"), std::string::npos) << r.out;
  const std::string bad = test::writeFile("bad.key", "xyz\n");
  r = test::run(kBin + "/ariadne-server --scene " + kScenes + "/maze2d.xml --listen 127.0.0.1:0 --key-file " + bad);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("bad.key:1"), std::string::npos) << r.out;
}

TEST(SplitSystemConfig, BadPoseCodingOptionsAreRefusedByName) {
  const std::string base = kBin + "/ariadne-client --device sim --server 127.0.0.1:9 --insecure ";
  for (const auto& [args, flag] :
       std::vector<std::pair<std::string, std::string>>{{"--pose-coding sometimes", "--pose-coding"},
                                                        {"--pose-coding deadband --keepalive-ms 0", "--keepalive-ms"},
                                                        {"--keepalive-ms 5000", "--keepalive-ms"},
                                                        {"--deadband-weber -1", "--deadband-weber"},
                                                        {"--deadband-floor -0.1", "--deadband-floor"},
                                                        {"--deadband-drift inf", "--deadband-drift"},
                                                        {"--deadband-weber fast", "--deadband-weber"}}) {
    const auto r = test::run(base + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find(flag), std::string::npos) << args << ": " << r.out;
  }
}

TEST(SplitSystemConfig, ServerSettingsFileErrorsNameFileLineAndField) {
  auto run = [](const std::string& text) {
    const std::string f = test::writeFile("server_bad.yaml", text);
    // `timeout`: a server that accepted one of these would otherwise serve on.
    return test::run("timeout 20 " + kBin + "/ariadne-server --scene " + kScenes + "/maze2d.xml --insecure --config " +
                     f);
  };
  auto r = run("window_ahead: 8\nresend_ms: 0\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("server_bad.yaml:2: resend_ms: 0.000000 is outside [1.000000, 60000.000000]"), std::string::npos)
      << r.out;
  r = run("windows: 3\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("server_bad.yaml:1: unknown setting 'windows'"), std::string::npos) << r.out;
  r = run("window_ahead: 2\nwindow_refresh: 4\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("window_refresh must not exceed window_ahead"), std::string::npos) << r.out;
  r = run("window_ahead: 8\n[1]: 2\n");  // escaped as YAML::TypedBadConversion before (tests/fuzz/fuzz_yaml)
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("server_bad.yaml:2: expected a setting name as each key"), std::string::npos) << r.out;
  r = run("window_ahead: 8\nresend_ms: 30\nwindow_ahead: 4\n");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("server_bad.yaml:3: duplicate key 'window_ahead' (first given at line 1)"), std::string::npos)
      << r.out;
  r = run("resend_ms: 30\nwindow_ahead: 4.9\n");  // a count is never cut from a real
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("server_bad.yaml:2: window_ahead: expected an integer, not '4.9'"), std::string::npos) << r.out;
  r = run("max_sessions: 4.0\n");
  EXPECT_NE(r.out.find("server_bad.yaml:1: max_sessions: expected an integer, not '4.0'"), std::string::npos) << r.out;
  r = run("window_ahead: 0\n");
  EXPECT_NE(r.out.find("server_bad.yaml:1: window_ahead: 0 is outside [1, 4096]"), std::string::npos) << r.out;
  r = run("static_world: yes\n");  // YAML 1.2's true and false only
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("server_bad.yaml:1: static_world: expected true or false, not 'yes'"), std::string::npos)
      << r.out;
  r = run("static_world: 1\n");
  EXPECT_NE(r.out.find("server_bad.yaml:1: static_world: expected true or false, not '1'"), std::string::npos) << r.out;
  r = run("window_margin: true\n");
  EXPECT_NE(r.out.find("server_bad.yaml:1: window_margin: expected a number"), std::string::npos) << r.out;
  r = run("window_ahead: 32\nwindow_max_cells: 16\n");
  EXPECT_NE(r.out.find("window_max_cells must not be below window_ahead"), std::string::npos) << r.out;
}

// --- a scripted peer against the real server ---

namespace {
// A scripted peer speaking to the server through the same transport a client uses.
struct Peer {
  std::unique_ptr<wire::ClientTransport> t;
  explicit Peer(const Server& s) : t(s.peer()) { t->ready(5000); }  // DDS: discovery first
  void send(const std::vector<std::uint8_t>& d) { t->send(wire::Stream::Control, d); }
  // The next datagram within `ms`, or empty.
  std::vector<std::uint8_t> receive(int ms) {
    if (!t->wait(ms)) return {};
    std::vector<std::uint8_t> d(65536);
    d.resize(t->receive(d));
    return d;
  }
  // The next datagram that opens under `link` as an envelope with `body`, within `ms`.
  bool expect(wire::SecureLink& link, wire::Envelope::BodyCase body, wire::Envelope& out, int ms, bool replay = true) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < until) {
      const auto d = receive(50);
      if (!d.empty() && link.unpack(d, out, replay) == wire::FrameStatus::Ok && out.body_case() == body) return true;
    }
    return false;
  }
};

// Opens a session as a client would (a Hello, the Challenge, the Hello with its cookie); the
// session's link is returned in `link`, the last Hello copy sent in `helloOut`.
bool openSession(Peer& peer, const wire::Key& psk, wire::SecureLink& link,
                 std::vector<std::uint8_t>* helloOut = nullptr) {
  wire::HelloAttempt attempt(scriptedHello(), psk);
  const wire::Answer a = wire::runAttempt(*peer.t, attempt, 5, helloOut);
  if (a.kind != wire::Answer::Kind::Welcome) return false;
  link.setKey(a.session_key);
  link.setSession(a.session);
  return true;
}

// A pose datagram at q on the session, with no cell hint.
std::vector<std::uint8_t> poseAt(wire::SecureLink& link, std::int64_t t, const Eigen::Vector3d& q) {
  wire::Envelope e;
  e.mutable_pose()->set_device_time_ns(t);
  e.mutable_pose()->mutable_position()->set_x(q.x());
  e.mutable_pose()->mutable_position()->set_y(q.y());
  e.mutable_pose()->mutable_position()->set_z(q.z());
  e.mutable_pose()->set_cell(-1);
  return link.pack(e);
}
}  // namespace

TEST_P(SplitSystem, ObstacleMovedOnRequestGivesANewEpochAndWindow) {
  Server s(transport(), "obstacle", 0, "corridor2d.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  Peer peer(s);
  wire::SecureLink link;
  ASSERT_TRUE(openSession(peer, wire::loadKeyFile(keyFile()), link));
  auto pose = [&](std::int64_t t) { return poseAt(link, t, Eigen::Vector3d(0.9, 0.9, 0)); };
  // Wait for the session's first plan: the answer to a pose carries the epoch.
  wire::Envelope hb;
  std::uint64_t epoch = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (int k = 1; epoch == 0 && std::chrono::steady_clock::now() < until; ++k) {
    peer.send(pose(k));
    if (peer.expect(link, wire::Envelope::kHeartbeat, hb, 50)) epoch = hb.heartbeat().epoch();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // the plan is on the worker thread
  }
  ASSERT_EQ(epoch, 1u);
  wire::Envelope move;
  move.mutable_move_obstacle()->set_obstacle(0);  // the left block, up out of the way
  move.mutable_move_obstacle()->mutable_xyz()->set_x(0.2325);
  move.mutable_move_obstacle()->mutable_xyz()->set_y(0.8);
  move.mutable_move_obstacle()->mutable_rpy();
  peer.send(link.pack(move));
  bool newWindow = false;
  for (int k = 0; k < 200 && !newWindow; ++k) {
    peer.send(pose(1000 + k));
    wire::Envelope e;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(30);
    while (std::chrono::steady_clock::now() < until && !newWindow) {
      const auto d = peer.receive(10);
      if (!d.empty() && link.unpack(d, e) == wire::FrameStatus::Ok) {
        if (e.has_heartbeat()) epoch = std::max(epoch, e.heartbeat().epoch());
        newWindow = e.has_channel() && e.channel().epoch() == 2;
      }
    }
  }
  EXPECT_EQ(epoch, 2u);
  EXPECT_TRUE(newWindow);
  EXPECT_FALSE(s.proc->waitFor("obstacle 0 moves to (0.2325, 0.8", 5).empty()) << s.proc->output();
}

// hole3d is refined along the channel (the default in 3-D). A user who stands in a cell left
// undecided there, beside the corridor, gets a refinement from where they are: a new epoch, and a
// window whose cell around them is passable and leads on.
TEST_P(SplitSystem, AUserOutOfTheRefinedCorridorGetsANewEpochAndAWindowThatLeadsOn) {
  // Where such a user may stand: the centre of an undecided cell the full build leads on from.
  Scene scene = loadScene(kScenes + "/hole3d.xml");
  ASSERT_TRUE(refinesAlongChannel(scene));
  planner::KauthamPlanner refined(scene, 1);
  ASSERT_EQ(refined.solve(), planner::PlanStatus::Solved);
  scene.planner.refine = Refinement::Full;
  planner::KauthamPlanner full(scene, 1);
  ASSERT_EQ(full.solve(), planner::PlanStatus::Solved);
  Eigen::Vector3d q = Eigen::Vector3d::Constant(NAN);
  for (std::size_t l = 0; l < refined.decomposition().leafCount() && std::isnan(q.x()); ++l) {
    const auto leaf = static_cast<std::int32_t>(l);
    const std::int32_t there = full.decomposition().locate(refined.cell(leaf).centre);
    if (refined.undecided(leaf) && full.passable(there) && !full.localChannel(there).empty() &&
        !full.checker().inCollision(refined.cell(leaf).centre))
      q = refined.cell(leaf).centre;
  }
  ASSERT_FALSE(std::isnan(q.x())) << "no undecided cell the full build leads on from";

  Server s(transport(), "refine", 0, "hole3d.xml", false, {"--log-level", "info"});
  ASSERT_TRUE(s.up) << s.proc->output();
  Peer peer(s);
  wire::SecureLink link;
  ASSERT_TRUE(openSession(peer, wire::loadKeyFile(keyFile()), link));
  auto pose = [&](std::int64_t t) { return poseAt(link, t, q); };
  std::uint64_t epoch = 0;
  std::optional<wire::WindowAssembler> window;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  for (int k = 1; std::chrono::steady_clock::now() < until && !(window && window->complete()); ++k) {
    peer.send(pose(k));
    const auto slice = std::chrono::steady_clock::now() + std::chrono::milliseconds(20);
    while (std::chrono::steady_clock::now() < slice) {
      const auto d = peer.receive(5);
      wire::Envelope e;
      if (d.empty() || link.unpack(d, e) != wire::FrameStatus::Ok) continue;
      if (e.has_heartbeat()) epoch = std::max(epoch, e.heartbeat().epoch());
      if (e.has_channel() && e.channel().epoch() >= 2) {
        if (!window) window.emplace(3, scene.lo, scene.hi);
        window->add(e.channel());
      }
    }
  }
  EXPECT_GE(epoch, 2u);
  ASSERT_TRUE(window && window->complete()) << "no whole window of a later epoch";
  std::vector<std::int32_t> ids;
  const guidance::CellModel m = window->build(&ids);
  const auto found = std::find(ids.begin(), ids.end(), window->currentCell());  // the server's id, to the local one
  ASSERT_NE(found, ids.end());
  const auto at = static_cast<std::int32_t>(found - ids.begin());
  EXPECT_TRUE(m.cells[std::size_t(at)].contains(q, 3));
  EXPECT_TRUE(m.passable(at)) << "the user's cell is still C_O after the refinement";
  EXPECT_TRUE(std::isfinite(m.cells[std::size_t(at)].potential));
  EXPECT_GE(m.nextCell(at), 0) << "the window does not lead on from the user's cell";
  EXPECT_FALSE(s.proc->waitFor("refined from (", 5).empty()) << s.proc->output();
}

// SE3 slices as a scripted client sees them: the first windows name init's (upright) slice; an
// orientation 8° on about the vertical gets a later epoch whose windows name it; a lying peg,
// for which no path exists, is told so and gets no window; a quaternion that is no rotation
// changes nothing.
TEST_P(SplitSystem, APosesOrientationMovesTheSliceAndTheWindowsNameIt) {
  Server s(transport(), "slices", 0, "peg_se3.xml", false, {"--log-level", "info"});
  ASSERT_TRUE(s.up) << s.proc->output();
  const Scene scene = loadScene(kScenes + "/peg_se3.xml");
  const Eigen::Quaterniond upright(rpyRotation(scene.init_rpy));
  const Eigen::Quaterniond yawed = Eigen::Quaterniond(Eigen::AngleAxisd(0.14, Eigen::Vector3d::UnitZ())) * upright;
  const Eigen::Quaterniond lying = Eigen::Quaterniond::Identity();
  Peer peer(s);
  wire::SecureLink link;
  ASSERT_TRUE(openSession(peer, wire::loadKeyFile(keyFile()), link));
  std::int64_t k = 0;
  std::uint64_t heard_epoch = 0;  // the newest epoch a heartbeat named
  // Poses at init with `o` (as `raw` when given) for up to `seconds`, until a whole window of an
  // epoch above `after` came (returned) or `stop` says so.
  const auto run = [&](const Eigen::Quaterniond& o, std::uint64_t after, double seconds,
                       const std::optional<std::array<double, 4>>& raw = std::nullopt,
                       std::string* refused = nullptr) -> std::optional<wire::WindowAssembler> {
    std::optional<wire::WindowAssembler> w;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until && !(w && w->complete())) {
      wire::Envelope e;
      auto* p = e.mutable_pose();
      p->set_device_time_ns(++k);
      wire::toWire(p->mutable_position(), scene.init);
      p->set_cell(-1);
      wire::toWire(p->mutable_orientation(), o);
      if (raw) {
        p->mutable_orientation()->set_x((*raw)[0]), p->mutable_orientation()->set_y((*raw)[1]);
        p->mutable_orientation()->set_z((*raw)[2]), p->mutable_orientation()->set_w((*raw)[3]);
      }
      peer.send(link.pack(e));
      const auto slot = std::chrono::steady_clock::now() + std::chrono::milliseconds(10);
      while (std::chrono::steady_clock::now() < slot) {
        const auto d = peer.receive(2);
        wire::Envelope in;
        if (d.empty() || link.unpack(d, in) != wire::FrameStatus::Ok) continue;
        if (in.has_refused() && refused) *refused = in.refused().reason();
        if (in.has_heartbeat()) heard_epoch = std::max(heard_epoch, in.heartbeat().epoch());
        if (in.has_channel() && in.channel().epoch() > after) {
          if (!w) w.emplace(3, scene.lo, scene.hi);
          w->add(in.channel());
        }
      }
    }
    return w && w->complete() ? w : std::nullopt;
  };
  const auto first = run(upright, 0, 10);
  ASSERT_TRUE(first) << "no whole window of the first slice";
  ASSERT_TRUE(first->slice().has_value());
  EXPECT_LT(first->slice()->angularDistance(upright), 1e-9);
  // 8° about the vertical: beyond the 5° step.
  const auto turned = run(yawed, first->epoch(), 10);
  ASSERT_TRUE(turned) << "no window of a later epoch after the turn\n" << s.proc->output();
  EXPECT_LT(turned->slice()->angularDistance(yawed), 1e-9);
  EXPECT_GT(turned->build().size(), 0u);
  EXPECT_FALSE(s.proc->waitFor("slice re-planned warm at rpy", 5).empty()) << s.proc->output();
  // Not a rotation (twice upright's quaternion, which normalised would be 8° from the slice and
  // re-planned): ignored, the slice and its epoch stay.
  const std::uint64_t before = heard_epoch;
  const Eigen::Vector4d twice = 2 * upright.coeffs();  // x y z w
  EXPECT_FALSE(run(yawed, turned->epoch(), 1.0, std::array<double, 4>{twice[0], twice[1], twice[2], twice[3]}));
  EXPECT_EQ(heard_epoch, before);
  EXPECT_FALSE(s.proc->waitFor("no unit quaternion: ignored", 5).empty()) << s.proc->output();
  // Lying down: no path, said, and no window of it.
  std::string refused;
  EXPECT_FALSE(run(lying, turned->epoch(), 3.0, std::nullopt, &refused));
  EXPECT_NE(refused.find("no path at this orientation"), std::string::npos) << refused;
}

TEST_P(SplitSystem, ForgedReplayedOversizedAndMalformedDatagramsAreCountedAndIgnored) {
  Server s(transport(), "attack");
  ASSERT_TRUE(s.up) << s.proc->output();
  const wire::Key psk = wire::loadKeyFile(keyFile());
  Peer peer(s);
  wire::SecureLink link;
  std::vector<std::uint8_t> helloBytes;
  ASSERT_TRUE(openSession(peer, psk, link, &helloBytes));
  auto pose = [&](std::int64_t t) {
    wire::Envelope e;
    e.mutable_pose()->set_device_time_ns(t);
    e.mutable_pose()->mutable_position()->set_x(0.5);
    e.mutable_pose()->mutable_position()->set_y(0.5);
    e.mutable_pose()->set_cell(-1);
    return link.pack(e);
  };
  const auto first = pose(1);
  peer.send(first);
  wire::Envelope hb;
  ASSERT_TRUE(peer.expect(link, wire::Envelope::kHeartbeat, hb, 5000));
  EXPECT_EQ(hb.heartbeat().device_time_ns(), 1);
  // The attacks.
  for (int k = 0; k < 5; ++k) peer.send(first);  // replays
  for (int k = 0; k < 4; ++k) {                  // forgeries: one bit flipped
    auto f = pose(100 + k);
    f[f.size() / 2] ^= 0x10;
    peer.send(f);
  }
  for (int k = 0; k < 3; ++k) peer.send(std::vector<std::uint8_t>(1500, 0xab));  // oversized
  for (int k = 0; k < 2; ++k) {  // malformed: a valid tag over bytes that are no envelope
    std::vector<std::uint8_t> junk(40, 0xff);
    wire::seal(junk, link.key());
    peer.send(junk);
  }
  peer.send(helloBytes);  // a copy of the hello opens nothing new: its Welcome comes again
  // Still served: a fresh pose is answered, then the counts.
  peer.send(pose(777));
  wire::Envelope answer;
  bool answered = false;
  for (int k = 0; k < 100 && !answered; ++k)
    answered = peer.expect(link, wire::Envelope::kHeartbeat, answer, 100) && answer.heartbeat().device_time_ns() == 777;
  EXPECT_TRUE(answered);
  wire::Envelope ask;
  ask.mutable_stats();
  peer.send(link.pack(ask));
  wire::Envelope stats;
  ASSERT_TRUE(peer.expect(link, wire::Envelope::kStats, stats, 5000));
  EXPECT_EQ(stats.stats().dropped_replayed(), 5u);
  EXPECT_EQ(stats.stats().dropped_forged(), 4u);
  EXPECT_EQ(stats.stats().dropped_oversized(), 3u);
  EXPECT_EQ(stats.stats().dropped_malformed(), 2u);
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0);
  // The server's totals: the session's drops; the hello's copy was answered, not counted.
  EXPECT_NE(s.proc->output().find("stopped: sessions 1,"), std::string::npos) << s.proc->output();
  EXPECT_NE(s.proc->output().find("dropped forged 4 replayed 5 malformed 2 oversized 3"), std::string::npos)
      << s.proc->output();
}

INSTANTIATE_TEST_SUITE_P(Transports, SplitSystem, ::testing::Values("udp", "dds"),
                         [](const ::testing::TestParamInfo<const char*>& i) { return std::string(i.param); });

// Over DDS: two servers of different scenes and three clients share one domain; each client finds
// its server by the scene's name alone.
TEST(SplitSystemDds, TwoServersAndThreeClientsOnOneDomain) {
  Server maze("dds", "two-maze", 0, "maze2d.xml"), corridor("dds", "two-corridor", 0, "corridor2d.xml");
  ASSERT_TRUE(maze.up) << maze.proc->output();
  ASSERT_TRUE(corridor.up) << corridor.proc->output();
  struct Run {
    const Server* server;
    std::string method, tag;
  };
  const std::vector<Run> runs = {{&maze, "channels", "maze-channels"},
                                 {&maze, "balls", "maze-balls"},
                                 {&corridor, "channels", "corridor-channels"}};
  std::vector<std::unique_ptr<test::Process>> clients;
  for (const auto& r : runs)
    clients.push_back(std::make_unique<test::Process>(
        clientArgs(*r.server, {"--method", r.method, "--until-goal", "--seconds", "60", "--json", reportPath(r.tag)}),
        (test::tempDir() / ("client-dds-" + r.tag + ".log")).string()));
  for (std::size_t k = 0; k < runs.size(); ++k) {
    ASSERT_EQ(clients[k]->wait(90), 0) << clients[k]->output();
    const auto j = readJson(reportPath(runs[k].tag));
    EXPECT_TRUE(j["completed"].get<bool>()) << runs[k].tag << j.dump(2);
    EXPECT_EQ(j["scene"], runs[k].server->scene);  // found the server of its own scene
    EXPECT_GT(j["channel_updates"].get<int>(), 0) << runs[k].tag;
  }
  maze.proc->signal(SIGTERM);
  corridor.proc->signal(SIGTERM);
  EXPECT_EQ(maze.proc->wait(10), 0);
  EXPECT_EQ(corridor.proc->wait(10), 0);
  EXPECT_NE(maze.proc->output().find("stopped: sessions 2"), std::string::npos) << maze.proc->output();
  EXPECT_NE(corridor.proc->output().find("stopped: sessions 1"), std::string::npos) << corridor.proc->output();
}
