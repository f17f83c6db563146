// ariadne-linktest against a real ariadne-server on loopback, over UDP and over DDS: the report's
// keys and their consistency, the impairment showing in what it measures, and the exit codes of
// its requirements and failures. Small loads only (a few sessions for a couple of seconds).
#include "split_support.h"

using namespace ariadne;
using namespace ariadne::test;

namespace {

std::vector<std::string> linktestArgs(const Server& s, const std::vector<std::string>& extra) {
  std::vector<std::string> argv{kBin + "/ariadne-linktest", "--key-file", keyFile(), "--quiet"};
  if (s.transport == "udp") argv.insert(argv.end(), {"--server", "127.0.0.1:" + std::to_string(s.port)});
  else
    argv.insert(argv.end(), {"--transport", "dds", "--scene-name", s.scene, "--dds-domain", std::to_string(kDomain)});
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

struct Outcome {
  int code = -1;
  std::string output;
  nlohmann::json report;
};

Outcome runLinktest(const Server& s, const std::string& tag, const std::vector<std::string>& extra) {
  const std::string json = reportPath(tag);
  std::vector<std::string> argv = linktestArgs(s, extra);
  argv.insert(argv.end(), {"--json", json});
  Process p(argv, (tempDir() / ("linktest-" + s.transport + "-" + tag + ".log")).string());
  Outcome o;
  o.code = p.wait(60);
  o.output = p.output();
  std::ifstream in(json);
  if (in) o.report = nlohmann::json::parse(in, nullptr, false);
  return o;
}

}  // namespace

class LinkTest : public ::testing::TestWithParam<const char*> {
 protected:
  std::string transport() const { return GetParam(); }
};

TEST_P(LinkTest, ReportHasTheIssueKeysAndItsCountsAgree) {
  Server s(transport(), "lt-keys");
  ASSERT_TRUE(s.up) << s.proc->output();
  const auto o = runLinktest(s, "keys", {"--clients", "4", "--rate", "500", "--seconds", "2"});
  ASSERT_EQ(o.code, 0) << o.output;
  const auto& j = o.report;
  ASSERT_TRUE(j.is_object()) << o.output;
  for (const char* k : {"clients", "transport", "rate_hz", "sent", "received", "loss", "rtt_us"})
    EXPECT_TRUE(j.contains(k)) << k << "\n" << j.dump(2);
  for (const char* k : {"p50", "p90", "p99", "max"}) EXPECT_TRUE(j["rtt_us"].contains(k)) << k;
  EXPECT_EQ(j["clients"], 4);
  EXPECT_EQ(j["transport"], transport());
  EXPECT_EQ(j["rate_hz"].get<double>(), 500.0);
  EXPECT_EQ(j["sessions"], 4);
  const double sent = j["sent"].get<double>(), received = j["received"].get<double>();
  EXPECT_LE(sent, 4 * 500 * 2 + 4) << j.dump(2);  // never more than the schedule
  EXPECT_GE(sent, 0.8 * 4 * 500 * 2) << j.dump(2);
  EXPECT_LE(received, sent);
  EXPECT_GE(received, 0.95 * sent) << j.dump(2);  // loopback, unloaded
  EXPECT_NEAR(j["loss"].get<double>(), 1.0 - received / sent, 1e-12);
  const auto& r = j["rtt_us"];
  EXPECT_GT(r["p50"].get<double>(), 0);
  EXPECT_LE(r["p50"].get<double>(), r["p90"].get<double>());
  EXPECT_LE(r["p90"].get<double>(), r["p99"].get<double>());
  EXPECT_LE(r["p99"].get<double>(), r["max"].get<double>());
  // The distribution: every answered pose in one bin, edges rising, the p50's bin among them.
  double inBins = 0, lastEdge = 0;
  bool p50Edge = false;
  for (const auto& b : r["bins"]) {
    EXPECT_GT(b[0].get<double>(), lastEdge);
    lastEdge = b[0].get<double>();
    inBins += b[1].get<double>();
    p50Edge = p50Edge || b[0].get<double>() == r["p50"].get<double>();
  }
  EXPECT_EQ(inBins, received);
  EXPECT_TRUE(p50Edge) << r.dump();
  // The server saw at least every pose that was answered.
  EXPECT_EQ(j["server_counted"]["sessions_answering"], 4) << j.dump(2);
  EXPECT_GE(j["server_counted"]["datagrams_received"].get<double>(), received);
  // Two seconds, each with its own counts adding up to the totals.
  double perSent = 0;
  for (const auto& p : j["per_second"]) perSent += p["sent"].get<double>();
  EXPECT_EQ(perSent, sent);
  EXPECT_GE(j["per_second"].size(), 2u);
  EXPECT_GE(j["windows_completed"].get<int>(), 4);  // each session got its channel window
  s.proc->signal(SIGTERM);
  ASSERT_EQ(s.proc->wait(10), 0);
  // Every session said Bye: the server closed them all.
  const std::string log = s.proc->output();
  int byes = 0;
  for (auto at = log.find("closed: bye"); at != std::string::npos; at = log.find("closed: bye", at + 1)) ++byes;
  EXPECT_EQ(byes, 4) << log;
}

TEST_P(LinkTest, ImpairedLinkShowsItsLossAndDelayInTheReport) {
  Server s(transport(), "lt-impair");
  ASSERT_TRUE(s.up) << s.proc->output();
  const auto o = runLinktest(s, "impair",
                             {"--clients", "2", "--rate", "500", "--seconds", "2", "--loss", "0.2", "--delay-ms", "10",
                              "--impair-seed", "7"});
  ASSERT_EQ(o.code, 0) << o.output;
  const auto& j = o.report;
  // 20 % each way: 1 - 0.8² = 36 % of round trips lost (2,000 poses: ±5 sigma is ±5.4 %).
  EXPECT_NEAR(j["loss"].get<double>(), 0.36, 0.054) << j.dump(2);
  EXPECT_GE(j["rtt_us"]["p50"].get<double>(), 20000.0);  // 10 ms each way
  EXPECT_LT(j["rtt_us"]["p50"].get<double>(), 200000.0);
  EXPECT_GT(j["impairment"]["lost"].get<int>(), 0);
  EXPECT_NE(j["impairment"]["applied"].get<std::string>().find("loss 0.2"), std::string::npos);
}

TEST_P(LinkTest, ImpairmentInTheServerShowsToTheLinkTestToo) {
  // The same shim in front of the server's transport: both ways, loss on the server's side.
  Server s(transport(), "lt-server-impair", 0, "maze2d.xml", false, {"--loss", "0.2", "--impair-seed", "5"});
  ASSERT_TRUE(s.up) << s.proc->output();
  EXPECT_NE(s.proc->output().find("link impaired: loss 0.200"), std::string::npos) << s.proc->output();
  const auto o = runLinktest(s, "server-impair", {"--clients", "2", "--rate", "500", "--seconds", "2"});
  ASSERT_EQ(o.code, 0) << o.output;
  EXPECT_NEAR(o.report["loss"].get<double>(), 0.36, 0.054) << o.report.dump(2);
  EXPECT_EQ(o.report["impairment"]["lost"], 0);  // none of it on the linktest's side
}

INSTANTIATE_TEST_SUITE_P(Transports, LinkTest, ::testing::Values("udp", "dds"),
                         [](const auto& info) { return std::string(info.param); });

namespace {
bool isPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[4] = {};
  in.read(magic, 4);
  return std::string(magic + 1, 3) == "PNG";
}
}  // namespace

// scripts/plots.py draws the round trips' distribution and the capacity curve from the reports
// the linktest and bench_udp_floor write, and names the file it cannot use (exit 2).
TEST(LinkTestCli, PlotsDrawTheRoundTripsAndTheCapacityFromItsReports) {
  Server s("udp", "lt-plots");
  ASSERT_TRUE(s.up) << s.proc->output();
  const auto o = runLinktest(s, "plots", {"--clients", "2", "--rate", "500", "--seconds", "1"});
  ASSERT_EQ(o.code, 0) << o.output;
  const auto dir = tempDir() / "capacity-plot";
  std::filesystem::create_directories(dir);
  const std::string plots = "/usr/bin/python3 " + kScenes + "/../../scripts/plots.py ";
  ASSERT_EQ(run(kBin + "/bench_udp_floor --datagrams 20000 > " + (dir / "floor.json").string()).exit_code, 0);
  std::filesystem::copy_file(reportPath("plots"), dir / "udp-2.json",
                             std::filesystem::copy_options::overwrite_existing);
  const std::string rttPng = (dir / "rtt.png").string(), capPng = (dir / "capacity.png").string();
  auto r = run(plots + "rtt " + rttPng + " " + reportPath("plots"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(isPng(rttPng));
  r = run(plots + "capacity " + capPng + " " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(isPng(capPng));
  // A report without the distribution (as before the bins were written) is named.
  nlohmann::json old = o.report;
  old["rtt_us"].erase("bins");
  const std::string oldPath = (dir / "old.json").string();
  std::ofstream(oldPath) << old.dump();
  r = run(plots + "rtt " + rttPng + " " + oldPath);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("old.json"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bins"), std::string::npos) << r.out;
}

TEST(LinkTestCli, RequirementsDecideTheExitCode) {
  Server s("udp", "lt-require");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::vector<std::string> base{"--clients", "2", "--rate", "200", "--seconds", "1"};
  auto with = [&](std::vector<std::string> more) {
    more.insert(more.begin(), base.begin(), base.end());
    return more;
  };
  auto held = runLinktest(s, "held", with({"--require", "loss<=0.5", "--require", "rtt_p99_us<1000000"}));
  EXPECT_EQ(held.code, 0) << held.output;
  EXPECT_TRUE(held.report["passed"].get<bool>());
  EXPECT_EQ(held.report["requirements"].size(), 2u);
  auto failed = runLinktest(s, "failed", with({"--require", "loss<=0.5", "--require", "rtt_p50_us<0.001"}));
  EXPECT_EQ(failed.code, 3) << failed.output;
  EXPECT_NE(failed.output.find("FAILED: rtt_p50_us<0.001"), std::string::npos) << failed.output;
  EXPECT_FALSE(failed.report["passed"].get<bool>());
  EXPECT_TRUE(failed.report["requirements"][0]["held"].get<bool>());
  EXPECT_FALSE(failed.report["requirements"][1]["held"].get<bool>());
}

TEST(LinkTestCli, BadRequirementsAndOptionsAreExitTwoWithTheReason) {
  const std::string common = kBin + "/ariadne-linktest --insecure --server 127.0.0.1:9 --clients 1 --seconds 1 ";
  auto r = run(common + "--require 'jitter<1'");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("unknown key 'jitter'"), std::string::npos) << r.out;
  r = run(common + "--require 'loss<abc'");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("'abc' is not a number"), std::string::npos) << r.out;
  r = run(common + "--require 'loss'");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  r = run(common + "--loss 1.5");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--loss"), std::string::npos) << r.out;
  r = run(common + "--outage 3");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--outage"), std::string::npos) << r.out;
  r = run(kBin + "/ariadne-linktest --insecure --server 127.0.0.1 --clients 1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--server"), std::string::npos) << r.out;
  r = run(kBin + "/ariadne-linktest --server 127.0.0.1:9 --clients 1");  // neither key nor --insecure
  EXPECT_EQ(r.exit_code, 2) << r.out;
}

TEST(LinkTestCli, NoServerIsExitOneAfterTheHandshakeTimeout) {
  const auto r = run(kBin +
                     "/ariadne-linktest --insecure --server 127.0.0.1:9 --clients 2 --seconds 1 "
                     "--handshake-timeout 1");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("no session opened"), std::string::npos) << r.out;
}

// Renamed options keep working with a deprecation line: --duration is --seconds (every tool's run
// length), --scene is --scene-name (in every other tool --scene is a file). Both at once is bad input.
TEST(LinkTestCli, DeprecatedOptionNamesStillWorkAndSaySo) {
  const std::string base = kBin +
                           "/ariadne-linktest --insecure --server 127.0.0.1:9 --clients 1 --handshake-timeout 1 ";
  auto r = run(base + "--duration 1");
  EXPECT_EQ(r.exit_code, 1) << r.out;  // taken: it ran, and found no server
  EXPECT_NE(r.out.find("warning: --duration is deprecated, use --seconds"), std::string::npos) << r.out;
  r = run(base + "--duration 1 --seconds 1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--duration and --seconds are one option"), std::string::npos) << r.out;
  r = run(base + "--scene maze2d --scene-name maze2d");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--scene and --scene-name are one option"), std::string::npos) << r.out;
}

TEST(LinkTestCli, AFullServerRefusesSomeSessionsAndTheTestSaysWhy) {
  Server s("udp", "lt-full", 0, "maze2d.xml", false, {"--max-sessions", "2"});
  ASSERT_TRUE(s.up) << s.proc->output();
  const auto o = runLinktest(s, "full", {"--clients", "4", "--rate", "200", "--seconds", "1"});
  EXPECT_EQ(o.code, 4) << o.output;
  EXPECT_EQ(o.report["sessions"], 2) << o.report.dump(2);
  EXPECT_EQ(o.report["refused"]["server full (2 sessions)"], 2) << o.report.dump(2);
  EXPECT_NE(o.output.find("server full"), std::string::npos) << o.output;
}

// A server that stops for a fifth of a second (descheduled on a loaded machine, paused by a
// debugger) loses no pose over DDS: the pose stream's history keeps what arrives meanwhile, 256
// samples a session (with 64, the same stop lost 0.3–2 % of the poses).
TEST(LinkTestDds, AServerStoppedForAFifthOfASecondLosesNoPose) {
  Server s("dds", "lt-stop");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string json = reportPath("stop");
  std::vector<std::string> argv = linktestArgs(s,
                                               {"--clients", "8", "--rate", "1000", "--seconds", "4", "--json", json});
  Process lt(argv, (tempDir() / "linktest-dds-stop.log").string());
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  s.proc->signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  s.proc->signal(SIGCONT);
  ASSERT_EQ(lt.wait(60), 0) << lt.output();
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in, nullptr, false);
  ASSERT_TRUE(j.is_object()) << lt.output();
  EXPECT_GE(j["rtt_us"]["max"].get<double>(), 150000.0) << "the stop did not fall in the run: " << j.dump(2);
  EXPECT_EQ(j["loss"].get<double>(), 0.0) << j.dump(2);
  EXPECT_GE(j["server_counted"]["datagrams_received"].get<double>(), j["sent"].get<double>()) << j.dump(2);
}
