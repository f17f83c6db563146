// A device that fails, in the real client against a real server on loopback: the fault-injection
// backend wraps the simulated device and fails on schedule. Each kind of failure zeroes the
// force in the tick that sees it, is logged once, and ends the run with exit code 5
// (--on-device-fault exit), or is waited out and guidance resumes (--on-device-fault wait).
#include "split_support.h"

using namespace ariadne;
using namespace ariadne::test;

namespace {

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(DeviceFaults, EachFailureZeroesTheForceAtOnceIsLoggedOnceAndEndsTheRunWithExitFive) {
  Server s("udp", "device-exit");
  ASSERT_TRUE(s.up) << s.proc->output();
  const struct {
    const char* plan;
    const char* seen;  // what the report and the log call it
  } cases[] = {{"fault@1500", "fault"},
               {"disconnect@1500", "unavailable"},
               {"nan@1500", "nan"},
               {"range@1500", "out-of-range"},
               {"motor@1500", "fault"}};  // motor: the reads are fine, the force is refused
  for (const auto& k : cases) {
    SCOPED_TRACE(k.plan);
    const std::string tag = "device-exit-" + std::string(k.plan).substr(0, std::string(k.plan).find('@')),
                      report = reportPath(tag);
    auto c = client(s, tag, {"--seconds", "20", "--device-faults", k.plan, "--json", report});
    ASSERT_EQ(c.wait(40), 5) << c.output();
    const auto j = readJson(report);
    const auto& d = j["device_faults"];
    EXPECT_EQ(d["first"], k.seen) << d.dump(2);
    EXPECT_EQ(d["first_tick"], 1499) << d.dump(2);  // the 1500th read is the loop's tick 1499
    EXPECT_EQ(d["ticks"], 1) << d.dump(2);          // the run ended in the tick that saw it
    EXPECT_EQ(d["episodes"], 1) << d.dump(2);
    EXPECT_EQ(d["max_force_n"].get<double>(), 0.0) << d.dump(2);  // the motors held nothing on that tick
    EXPECT_TRUE(d["ended_run"].get<bool>()) << d.dump(2);
    EXPECT_EQ(j["loop"]["ticks"], 1500) << j["loop"].dump(2);
    EXPECT_GT(j["peak_force_n"].get<double>(), 0.0) << "guidance was felt before the failure";
    EXPECT_EQ(count(c.output(), "device fault-injection: " + std::string(k.seen) + " at tick 1499: force zeroed"), 1)
        << c.output();
  }
  // Nothing was left behind: the server saw each session end and stops cleanly.
  s.proc->signal(SIGTERM);
  ASSERT_EQ(s.proc->wait(10), 0) << s.proc->output();
  const std::string line = s.proc->waitFor("stopped:", 1);
  EXPECT_NE(line.find("sessions 5"), std::string::npos) << line;
}

TEST(DeviceFaults, ADeviceThatReturnsIsWaitedForAndGuidanceResumesToTheGoal) {
  Server s("udp", "device-wait");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("device-wait");
  auto c = client(s, "device-wait",
                  {"--until-goal", "--seconds", "60", "--device-faults", "disconnect@2000,return@5000",
                   "--on-device-fault", "wait", "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  const auto& d = j["device_faults"];
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  EXPECT_EQ(d["episodes"], 1) << d.dump(2);
  EXPECT_EQ(d["ticks"], 3000) << d.dump(2);  // reads 2000 to 4999
  EXPECT_EQ(d["first"], "unavailable") << d.dump(2);
  EXPECT_EQ(d["max_force_n"].get<double>(), 0.0) << d.dump(2);
  EXPECT_FALSE(d["ended_run"].get<bool>()) << d.dump(2);
  EXPECT_EQ(d["policy"], "wait");
  // The session stayed open through 3 s without poses, longer than the 2 s in which the server
  // closes a silent session: the link's keep-alives held it, and its answers kept coming.
  EXPECT_EQ(j["link"]["reconnects"], 0) << j["link"].dump(2);
  EXPECT_LT(j["link"]["longest_silence_s"].get<double>(), 0.5) << j["link"].dump(2);
  EXPECT_EQ(count(c.output(), "device fault-injection: unavailable at tick 1999: force zeroed; waiting for it"), 1)
      << c.output();
}

TEST(DeviceFaults, BadPlansAndPoliciesAreRefusedNamingWhat) {
  Server s("udp", "device-bad");
  ASSERT_TRUE(s.up) << s.proc->output();
  const struct {
    std::vector<std::string> args;
    const char* says;
  } cases[] = {
      {{"--device-faults", "boom@3"}, "item 'boom@3': KIND is fault, disconnect, nan, range, stall, motor or return"},
      {{"--device-faults", "fault@0"}, "item 'fault@0': TICK must be a whole number >= 1"},
      {{"--device-faults", "fault@x"}, "item 'fault@x': TICK must be a whole number >= 1"},
      {{"--device-faults", "fault@5,nan@3"}, "item 'nan@3': ticks must increase"},
      {{"--device-faults", "fault"}, "item 'fault': expected KIND@TICK"},
      {{"--on-device-fault", "maybe"}, "--on-device-fault: 'exit' or 'wait' (got 'maybe')"},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.says);
    auto c = client(s, "device-bad", k.args);
    EXPECT_EQ(c.wait(20), 2) << c.output();
    EXPECT_NE(c.output().find(k.says), std::string::npos) << c.output();
  }
}

// ariadne-devicecheck: the capability record, 1 kHz timing with zero force, and the force test
// only with consent; a failing device is exit 5 naming what failed.
TEST(DeviceCheck, PrintsTheCapabilitiesAndTimingAndPushesNothingWithoutConsent) {
  const std::string out = (tempDir() / "devicecheck.json").string();
  Process p({kBin + "/ariadne-devicecheck", "--device", "sim", "--seconds", "0.3", "--json", out},
            (tempDir() / "devicecheck.log").string());
  ASSERT_EQ(p.wait(20), 0) << p.output();
  const auto j = readJson(out);
  EXPECT_EQ(j["device"], "sim");
  EXPECT_EQ(j["capabilities"]["max_force_n"].get<double>(), DeviceCapabilities{}.max_force);
  EXPECT_EQ(j["capabilities"]["workspace_hi_m"][0].get<double>(), DeviceCapabilities{}.workspace_hi.x());
  EXPECT_EQ(j["timing"]["ticks"], 300) << j.dump(2);
  EXPECT_GE(j["timing"]["lateness_p99_us"].get<double>(), 0.0);
  EXPECT_FALSE(j["force_test"]["run"].get<bool>());
  EXPECT_TRUE(j["failure"].is_null()) << j.dump(2);
  EXPECT_NE(p.output().find("force test: not run (--force-test"), std::string::npos) << p.output();
  EXPECT_NE(p.output().find("device sim: workspace"), std::string::npos) << p.output();
}

// A device that senses orientation (the simulated one with its gimbal) has it read each tick
// with the position; one that does not gets no orientation key.
TEST(DeviceCheck, ReadsTheOrientationEachTickOfADeviceThatSensesIt) {
  for (const bool gimbal : {true, false}) {
    const std::string out = (tempDir() / (gimbal ? "devicecheck-gimbal.json" : "devicecheck-nogimbal.json")).string();
    std::vector<std::string> argv{kBin + "/ariadne-devicecheck", "--device", "sim", "--seconds", "0.2", "--json", out};
    if (gimbal) argv.insert(argv.end(), {"--device-options", "gimbal"});
    Process p(argv, (tempDir() / "devicecheck-gimbal.log").string());
    ASSERT_EQ(p.wait(20), 0) << p.output();
    const auto j = readJson(out);
    EXPECT_EQ(j["capabilities"]["orientation"].get<bool>(), gimbal) << j.dump(2);
    ASSERT_EQ(j.contains("orientation"), gimbal) << j.dump(2);
    if (gimbal) {
      EXPECT_EQ(j["orientation"]["reads"], 200) << j.dump(2);
      EXPECT_EQ(j["orientation"]["failed"], 0) << j.dump(2);
      EXPECT_EQ(j["orientation"]["last_xyzw"], nlohmann::json::array({0.0, 0.0, 0.0, 1.0})) << j.dump(2);
      EXPECT_NE(p.output().find("orientation: 200 reads, 0 failed"), std::string::npos) << p.output();
    }
  }
}

TEST(DeviceCheck, TheForceTestWithConsentMovesTheFreeStylusAlongEachAxis) {
  const std::string out = (tempDir() / "devicecheck-force.json").string();
  Process p({kBin + "/ariadne-devicecheck", "--seconds", "0.1", "--force-test", "--json", out},
            (tempDir() / "devicecheck-force.log").string());
  ASSERT_EQ(p.wait(20), 0) << p.output();
  const auto j = readJson(out);
  const auto& ft = j["force_test"];
  EXPECT_TRUE(ft["passed"].get<bool>()) << ft.dump(2);
  EXPECT_LE(ft["peak_n"].get<double>(), 0.5);
  for (int a = 0; a < 3; ++a) EXPECT_GT(ft["moved_mm"][a].get<double>(), 0.5) << "axis " << a << ": " << ft.dump(2);
}

TEST(DeviceCheck, AFailingDeviceIsExitFiveNamingTheFaultAndBadOptionsExitTwo) {
  Process failing({kBin + "/ariadne-devicecheck", "--seconds", "1", "--device-faults", "fault@100", "--json", "-"},
                  (tempDir() / "devicecheck-fault.log").string());
  ASSERT_EQ(failing.wait(20), 5) << failing.output();
  EXPECT_NE(failing.output().find("device fault-injection: fault at tick 99: force zeroed"), std::string::npos)
      << failing.output();
  const struct {
    std::vector<std::string> args;
    const char* says;
  } bad[] = {{{"--device", "falcon"}, "--device falcon: no libariadne_device_falcon.so in "},
             {{"--seconds", "0"}, "--seconds"},
             {{"--device-faults", "melt@3"}, "item 'melt@3'"}};
  for (const auto& b : bad) {
    std::vector<std::string> argv{kBin + "/ariadne-devicecheck"};
    argv.insert(argv.end(), b.args.begin(), b.args.end());
    Process p(argv, (tempDir() / "devicecheck-bad.log").string());
    EXPECT_EQ(p.wait(20), 2) << p.output();
    EXPECT_NE(p.output().find(b.says), std::string::npos) << p.output();
  }
}
