// What real networks do to the split system, over UDP and over DDS: a lossy, jittery link; a
// two-second outage; a server restart; a flood of forged datagrams beside a legitimate session.
// The impairment is the user-space shim (no netem here) in the client; the flood comes from this
// test through the same transports, bounded in count and time, on loopback.
#include <random>

#include "split_support.h"

using namespace ariadne;
using namespace ariadne::test;

namespace {

constexpr double kDeviceMaxForce = 3.3;   // N: the simulated Omni's limit (DeviceCapabilities)
constexpr double kDeviceMaxRate = 300.0;  // N/s: its force-rate limit

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

class Faults : public ::testing::TestWithParam<const char*> {
 protected:
  std::string transport() const { return GetParam(); }
};

TEST_P(Faults, TwentyPercentLossAndJitterStillGuideTheOperatorWithoutCollisions) {
  Server s(transport(), "lossy");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("lossy");
  auto c = client(s, "lossy",
                  {"--until-goal", "--seconds", "90", "--method", "channels", "--loss", "0.2", "--delay-ms", "50",
                   "--jitter-ms", "20", "--impair-seed", "3", "--link-timeout", "0.25", "--json", report});
  ASSERT_EQ(c.wait(120), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  EXPECT_LE(j["peak_force_n"].get<double>(), kDeviceMaxForce + 1e-9);
  // The link really was that bad: a fifth of the datagrams lost, round trips of 2 × (50 ± 20) ms.
  const auto& imp = j["link"]["impairment"];
  const double lost = imp["lost"].get<double>(), passed = imp["passed"].get<double>();
  EXPECT_NEAR(lost / (lost + passed), 0.2, 0.03) << imp.dump(2);
  EXPECT_GE(j["link"]["rtt_p50_us"].get<double>(), 60000.0) << j["link"].dump(2);
  EXPECT_LE(j["link"]["rtt_p50_us"].get<double>(), 200000.0) << j["link"].dump(2);
  // Late and lossy, but never silent for longer than a link timeout set above the worst round
  // trip (the first answer alone takes up to 140 ms here; the default 0.1 s would fade at start).
  EXPECT_EQ(j["watchdog"]["fades"], 0) << j.dump(2);
}

TEST_P(Faults, TwoSecondOutageFadesTheForceInTimeAndGuidanceReturnsSmoothly) {
  Server s(transport(), "outage");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("outage");
  const double timeout = 0.1, fade = 0.3;
  auto c = client(s, "outage",
                  {"--until-goal", "--seconds", "90", "--outage", "3:2", "--link-timeout", std::to_string(timeout),
                   "--fade", std::to_string(fade), "--json", report});
  ASSERT_EQ(c.wait(120), 0) << c.output();
  const auto j = readJson(report);
  const auto& w = j["watchdog"];
  EXPECT_GE(w["fades"].get<int>(), 1) << w.dump(2);
  EXPECT_EQ(w["min_gain"].get<double>(), 0.0) << w.dump(2);  // all the way to zero
  // Over the configured time, ending on the first tick past it (however late the loop ran).
  const double gap = longestTickGapS(j);
  EXPECT_LE(w["longest_fade_s"].get<double>(), fade + gap + 0.002) << w.dump(2) << j["loop"].dump(2);
  // From the last datagram to no guidance: the timeout, then the fade (a tick or two of margin).
  EXPECT_LE(w["silence_to_zero_s"].get<double>(), timeout + fade + gap + 0.02) << w.dump(2);
  EXPECT_GE(w["silence_to_zero_s"].get<double>(), timeout + fade - 0.02) << w.dump(2);
  // The link was silent about as long as the outage.
  EXPECT_NEAR(j["link"]["longest_silence_s"].get<double>(), 2.0, 0.3) << j["link"].dump(2);
  EXPECT_GT(j["link"]["impairment"]["outage_lost"].get<int>(), 0);
  // Smoothly back: while the guidance returns, the force never steps by more than the device's
  // rate limit allows in one tick (plus the damping's share).
  EXPECT_GT(w["max_return_step_n"].get<double>(), 0.0) << w.dump(2);
  EXPECT_LE(w["max_return_step_n"].get<double>(), kDeviceMaxRate * 1e-3 + 0.05) << w.dump(2);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_LE(j["peak_force_n"].get<double>(), kDeviceMaxForce + 1e-9);
}

TEST_P(Faults, ServerRestartMidRunAndTheClientResumesWithinOneSecond) {
  // A port below the ephemeral range, so that no other test's server is handed it meanwhile.
  const int fixed = 21000 + int(getpid() % 10000);
  auto a = std::make_unique<Server>(transport(), "restart-a", fixed);
  ASSERT_TRUE(a->up) << a->proc->output();
  const std::string report = reportPath("restart");
  auto c = client(*a, "restart", {"--until-goal", "--seconds", "90", "--json", report});
  ASSERT_FALSE(c.waitFor("session 1", 10).empty()) << c.output();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  a->proc->signal(SIGTERM);  // a clean restart: the server stops, and starts again at once
  ASSERT_EQ(a->proc->wait(10), 0) << a->proc->output();
  Server b(transport(), "restart-b", fixed);
  const auto up = std::chrono::steady_clock::now();
  ASSERT_TRUE(b.up) << b.proc->output();
  ASSERT_FALSE(c.waitFor("link back", 5).empty()) << c.output();
  const auto back = std::chrono::steady_clock::now();
  EXPECT_LE(seconds(up, back), 1.0) << c.output();
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_GE(j["link"]["reconnects"].get<int>(), 1) << j["link"].dump(2);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_LE(j["peak_force_n"].get<double>(), kDeviceMaxForce + 1e-9);
}

TEST_P(Faults, FloodOfForgedDatagramsLeavesALegitimateSessionUnaffected) {
  Server s(transport(), "flood");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("flood");
  auto c = client(s, "flood", {"--until-goal", "--seconds", "90", "--json", report});
  ASSERT_FALSE(c.waitFor("session 1", 10).empty()) << c.output();
  // 16 forging sources, 60,000 datagrams of random bytes in 20 k/s bursts: bounded and on loopback.
  std::unique_ptr<wire::ClientGroup> flood;
  if (transport() == "udp") {
    flood = wire::makeUdpClientGroup("127.0.0.1", std::uint16_t(s.port), 16);
  } else {
    wire::DdsSettings d;
    d.domain = kDomain;
    flood = wire::makeDdsClientGroup(s.scene, d, 16);
    ASSERT_TRUE(flood->ready(5000));
  }
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> len(16, 1200), byte(0, 255);
  std::vector<std::uint8_t> junk(1200);
  std::uint64_t sent = 0;
  const auto start = std::chrono::steady_clock::now();
  while (sent < 60000 && seconds(start, std::chrono::steady_clock::now()) < 10) {
    for (int k = 0; k < 200; ++k, ++sent) {
      const std::size_t n = std::size_t(len(rng));
      for (std::size_t b = 0; b < n; ++b) junk[b] = std::uint8_t(byte(rng));
      flood->send(sent % 16, sent % 2 ? wire::Stream::Pose : wire::Stream::Control,
                  std::span<const std::uint8_t>(junk.data(), n));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  flood.reset();
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  EXPECT_EQ(j["watchdog"]["fades"], 0) << j.dump(2);
  EXPECT_EQ(j["link"]["reconnects"], 0) << j.dump(2);
  EXPECT_GE(j["link"]["quality_min"].get<double>(), 0.9) << j["link"].dump(2);
  EXPECT_LT(j["link"]["rtt_p99_us"].get<double>(), 20000.0) << j["link"].dump(2);
  s.proc->signal(SIGTERM);
  ASSERT_EQ(s.proc->wait(10), 0);
  // The server dropped the forgeries as forged or malformed, and opened no session for them.
  const std::string line = s.proc->waitFor("stopped:", 1);
  ASSERT_FALSE(line.empty()) << s.proc->output();
  const auto number = [&](const std::string& after) {
    const auto at = line.find(after);
    return at == std::string::npos ? -1.0 : std::stod(line.substr(at + after.size()));
  };
  EXPECT_EQ(number("sessions "), 1.0) << line;
  const double dropped = number("dropped forged ") + number("malformed ") + number("oversized ");
  EXPECT_LE(dropped, double(sent)) << line;
  // UDP delivers them all on loopback; DDS keeps the last pose sample per source, so fewer arrive.
  EXPECT_GE(dropped, transport() == "udp" ? 0.95 * double(sent) : 100.0) << line << " of " << sent;
}

INSTANTIATE_TEST_SUITE_P(Transports, Faults, ::testing::Values("udp", "dds"),
                         [](const auto& info) { return std::string(info.param); });
