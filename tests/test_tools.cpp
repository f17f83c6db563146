// What every tool's command line shares: --version, a checked --log-level, logs on stderr so that
// stdout holds only the tool's own output (the client's --json - parses), SPDLOG_LEVEL honoured.
#include "ariadne/common/version.h"
#include "split_support.h"
#include "test_support.h"

using namespace ariadne;
using namespace ariadne::test;

TEST(Tools, EveryToolPrintsItsVersionOnStdoutAndExitsZero) {
  for (const std::string t : {"ariadne-client", "ariadne-server", "ariadne-linktest", "ariadne-plan",
                              "ariadne-experiment", "ariadne-loopbench", "ariadne-devicecheck", "ariadne-replay"}) {
    const RunResult r = run(kBin + "/" + t + " --version 2>/dev/null");
    EXPECT_EQ(r.exit_code, 0) << t << ": " << r.out;
    EXPECT_EQ(r.out.rfind(t + " " + std::string(ARIADNE_VERSION), 0), 0u) << t << ": " << r.out;
    const bool speaks = t == "ariadne-client" || t == "ariadne-server" || t == "ariadne-linktest";
    EXPECT_EQ(r.out.find("(protocol " + std::to_string(wire::kProtocolVersion) + ")") != std::string::npos, speaks)
        << t << ": " << r.out;
  }
}

TEST(Tools, ABadLogLevelIsExitTwoNamingTheOption) {
  for (const std::string t : {"ariadne-client", "ariadne-server", "ariadne-linktest", "ariadne-experiment",
                              "ariadne-plan", "ariadne-replay", "ariadne-loopbench", "ariadne-devicecheck"}) {
    const RunResult r = run(kBin + "/" + t + " --log-level loud");
    EXPECT_EQ(r.exit_code, 2) << t << ": " << r.out;
    EXPECT_NE(r.out.find("--log-level: loud not in {trace,debug,info,warn,error,critical,off}"), std::string::npos)
        << t << ": " << r.out;
  }
}

TEST(Tools, TheClientsJsonOnStdoutParsesWhileItsLogsGoToStderr) {
  Server s("udp", "tools");
  ASSERT_TRUE(s.up) << s.proc->output();
  std::string command;
  for (const auto& a : clientArgs(s, {"--seconds", "1.5", "--json", "-"})) command += "'" + a + "' ";
  const std::string err = (tempDir() / "tools-client.err").string();
  const RunResult r = run(command + "2>'" + err + "'");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << "stdout is not JSON:\n" << r.out;
  EXPECT_TRUE(j.contains("collisions")) << r.out;
  std::ifstream in(err);
  const std::string logs((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(logs.find("[client] [info]"), std::string::npos) << logs;
  // SPDLOG_LEVEL=off (no --log-level given): no log line at all, the JSON as before.
  const RunResult quiet = run("SPDLOG_LEVEL=off " + command + "2>'" + err + "'");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.out;
  EXPECT_FALSE(nlohmann::json::parse(quiet.out, nullptr, false).is_discarded()) << quiet.out;
  std::ifstream again(err);
  const std::string none((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>());
  EXPECT_EQ(none.find("[client] ["), std::string::npos) << none;
}

// The device check's --json - is the whole of stdout; its summary lines go to stderr then.
TEST(Tools, TheDeviceChecksJsonOnStdoutParses) {
  const RunResult r = run(kBin + "/ariadne-devicecheck --seconds 0.2 --json - 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << "stdout is not JSON:\n" << r.out;
  EXPECT_EQ(j["device"], "sim") << r.out;
}
