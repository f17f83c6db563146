// Guidance over long and lossy links (label wan; docs/operations.md has the table): the real
// server, with a static world, and the real client with its link impaired both ways (one-way
// delay, jitter a fifth of it, loss), the simulated operator guided by the channels on maze2d.
// Each run must connect, complete, collide no more than the same run unimpaired (none), never
// find the user outside the cached window, and fade only where the cache ran out. Each prints
// its row of the table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "split_support.h"

using namespace ariadne::test;

namespace {

struct Run {
  bool ok = false;
  std::string why;
  nlohmann::json report;
};

Run guided(const std::string& tag, int delay_ms, double loss, const std::vector<std::string>& extra = {}) {
  Run r;
  Server s("udp", tag, 0, "maze2d.xml", false, {"--static-world"});
  if (!s.up) {
    r.why = s.proc->output();
    return r;
  }
  const std::string report = reportPath(tag);
  std::vector<std::string> args{"--method", "channels", "--until-goal", "--seconds", "60", "--json", report};
  if (delay_ms > 0 || loss > 0)
    args.insert(args.end(), {"--delay-ms", std::to_string(delay_ms), "--jitter-ms", std::to_string(delay_ms / 5),
                             "--loss", std::to_string(loss)});
  args.insert(args.end(), extra.begin(), extra.end());
  auto c = client(s, tag, args);
  const int rc = c.wait(90);
  s.proc->signal(SIGTERM);
  s.proc->wait(10);
  if (rc != 0) {
    r.why = "client exit " + std::to_string(rc) + "\n" + c.output();
    return r;
  }
  r.report = readJson(report);
  r.ok = true;
  return r;
}

void expectGuidedThrough(const Run& r, const std::string& what) {
  ASSERT_TRUE(r.ok) << what << ": " << r.why;
  const auto& j = r.report;
  const auto& w = j["watchdog"];
  std::printf("| %s | %s | %.1f | %d | %d | %d | %d / %d | %d | %.0f / %.0f | %d |\n", what.c_str(),
              j["completed"].get<bool>() ? "yes" : "no", j["time_s"].get<double>(), j["collisions"].get<int>(),
              j["loop"]["out_of_window_ticks"].get<int>(), j["loop"]["window_end_ticks"].get<int>(),
              w["fades_out_of_cache"].get<int>(), w["fades"].get<int>(), j["channel_updates"].get<int>(),
              j["link"]["rtt_p50_us"].get<double>() * 1e-3, j["link"]["rtt_p99_us"].get<double>() * 1e-3,
              j["link"]["dropped"].get<int>());
  EXPECT_TRUE(j["completed"].get<bool>()) << what << "\n" << j.dump(2);
  EXPECT_TRUE(w["static_world"].get<bool>()) << what;
  // What the link delivers, out of order as jitter leaves it, is taken: a 64-wide replay window
  // once dropped half of it at 1 s ± 200 ms. A few copies of the handshake's messages may be.
  EXPECT_LE(j["link"]["dropped"].get<int>(), 10) << what << "\n" << j["link"].dump(2);
  // The same run unimpaired (the table's first row) has none, as every guided run on the maze.
  EXPECT_EQ(j["collisions"].get<int>(), 0) << what << "\n" << j.dump(2);
  EXPECT_EQ(j["loop"]["out_of_window_ticks"].get<int>(), 0) << what << "\n" << j.dump(2);
  // A static world: no model goes stale; a fade only where the cache ran out.
  EXPECT_EQ(w["fades_stale_model"].get<int>(), 0) << what;
  EXPECT_EQ(w["fades"].get<int>(), w["fades_out_of_cache"].get<int>()) << what;
  if (w["fades"].get<int>() > 0) {
    EXPECT_GT(j["loop"]["window_end_ticks"].get<int>(), 0) << what << "\n" << j.dump(2);
  }
}

struct Link {
  int delay_ms;
  double loss;
};

// How gtest prints a row of the table.
std::ostream& operator<<(std::ostream& os, const Link& l) { return os << l.delay_ms << " ms one way, loss " << l.loss; }

class Wan : public ::testing::TestWithParam<Link> {};

TEST_P(Wan, ChannelsOnTheMazeConnectCompleteAndStayInTheCachedWindow) {
  const Link l = GetParam();
  const std::string what = std::to_string(l.delay_ms) + " ms, " + std::to_string(std::lround(l.loss * 100)) + " %";
  expectGuidedThrough(guided("wan-" + std::to_string(l.delay_ms) + "-" + std::to_string(std::lround(l.loss * 100)),
                             l.delay_ms, l.loss),
                      what);
}

std::vector<Link> table() {
  std::vector<Link> t;
  for (int d : {0, 25, 75, 150, 300, 500})
    for (double p : {0.0, 0.05, 0.2}) t.push_back({d, p});
  return t;
}

INSTANTIATE_TEST_SUITE_P(Table, Wan, ::testing::ValuesIn(table()), [](const auto& info) {
  return std::to_string(info.param.delay_ms) + "ms_" + std::to_string(std::lround(info.param.loss * 100)) + "pct";
});

// A satellite link and then some: 1 s each way, 30 % loss. The handshake has 15 s.
TEST(WanLong, OneSecondEachWayAndThirtyPercentLossConnectsAndCompletes) {
  expectGuidedThrough(guided("wan-1000-30", 1000, 0.3, {"--handshake-timeout", "15"}), "1000 ms, 30 %");
}

}  // namespace
