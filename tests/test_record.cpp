// --record and ariadne-replay (docs/record.md): a real server and simulated client on loopback
// record a session whose obstacle moves, whose goal changes and whose device fails and comes
// back; the replay computes every force again and finds it as the device was sent. A record
// with one force altered, cut short, or replayed against another scene is told apart.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "split_support.h"

using namespace ariadne;
using namespace ariadne::test;

namespace {

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Where each tick record's ticks ('T': a count, then the ticks) start, and how many it holds.
std::vector<std::pair<std::size_t, std::uint32_t>> tickRecords(const std::string& rec) {
  std::vector<std::pair<std::size_t, std::uint32_t>> out;
  std::size_t at = std::strlen("ARIADNE-RECORD 1\n");
  while (at + 5 <= rec.size()) {
    std::uint32_t n, count;
    std::memcpy(&n, rec.data() + at + 1, 4);
    if (rec[at] == 'T') {
      std::memcpy(&count, rec.data() + at + 5, 4);
      out.emplace_back(at + 9, count);
    }
    at += 5 + n;
  }
  return out;
}

constexpr std::size_t kTick = 137, kTickFlags = 112, kTickForce = 113;

}  // namespace

TEST(Record, ASessionReplaysWithEveryForceAsTheDeviceWasSentAndAnAlteredOneIsFound) {
  Server s("udp", "record", 0, "corridor2d.xml");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string rec = (tempDir() / "session.rec").string(), report = reportPath("record");
  auto c = client(s, "record",
                  {"--until-goal", "--seconds", "60", "--obstacle-at", "1:0:0.2325,0.8", "--goal-at", "2:0.8,0.2",
                   "--device-faults", "disconnect@2500,return@3000", "--on-device-fault", "wait", "--record", rec,
                   "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  ASSERT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["record"]["dropped_ticks"], 0) << j.dump(2);
  EXPECT_FALSE(j["record"]["write_failed"].get<bool>()) << j.dump(2);

  const std::string replay = kBin + "/ariadne-replay ";
  auto r = run(replay + rec + " --json - 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto rj = nlohmann::json::parse(r.out);
  EXPECT_TRUE(rj["complete"].get<bool>()) << rj.dump(2);
  EXPECT_EQ(rj["ticks"], j["record"]["ticks"]) << rj.dump(2);
  EXPECT_EQ(rj["mismatched"], 0) << rj.dump(2);
  EXPECT_EQ(rj["max_difference_n"].get<double>(), 0.0) << rj.dump(2);
  EXPECT_GT(rj["compared"].get<int>(), 1000) << rj.dump(2);
  EXPECT_GE(rj["fault_ticks"].get<int>(), 400) << rj.dump(2);  // the device away for 500 ticks
  EXPECT_GE(rj["windows"].get<int>(), 2) << rj.dump(2);
  EXPECT_GE(rj["worlds"].get<int>(), 2) << rj.dump(2);  // the moved obstacle, the new goal
  EXPECT_EQ(rj["requests"], 2) << rj.dump(2);

  // One force altered by a micronewton: found, at its tick.
  std::string bytes = readAll(rec);
  // The first tick past the hundredth that ran the force stage.
  std::size_t at = 0, seen = 0;
  for (const auto& [first, count] : tickRecords(bytes)) {
    for (std::size_t k = 0; k < count && at == 0; ++k)
      if (seen++ >= 100 && (bytes[first + k * kTick + kTickFlags] & 1)) at = first + k * kTick;
    if (at) break;
  }
  ASSERT_GT(at, 0u);
  std::uint64_t tick;
  double fx;
  std::memcpy(&tick, bytes.data() + at, 8);
  std::memcpy(&fx, bytes.data() + at + kTickForce, 8);
  fx += 1e-6;
  std::memcpy(bytes.data() + at + kTickForce, &fx, 8);
  const std::string altered = (tempDir() / "altered.rec").string();
  std::ofstream(altered, std::ios::binary) << bytes;
  r = run(replay + altered + " --json - 2>/dev/null");
  EXPECT_EQ(r.exit_code, 3) << r.out;
  const auto aj = nlohmann::json::parse(r.out);
  EXPECT_EQ(aj["mismatched"], 1) << aj.dump(2);
  EXPECT_EQ(aj["first_mismatch"]["tick"], tick) << aj.dump(2);
  // ... unless the tolerance allows it.
  EXPECT_EQ(run(replay + altered + " --tolerance 2e-6").exit_code, 0);

  // A tick missing from the middle (lost while recording): bad input, named.
  std::string gap = bytes;
  const std::uint64_t later = tick + 5;
  std::memcpy(gap.data() + at, &later, 8);
  const std::string gapped = (tempDir() / "gapped.rec").string();
  std::ofstream(gapped, std::ios::binary) << gap;
  r = run(replay + gapped);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("ticks are missing"), std::string::npos) << r.out;
  // Cut short inside a record: bad input, named with its byte.
  const std::string cut = (tempDir() / "cut.rec").string();
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, at + 10);
  r = run(replay + cut);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("truncated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cut.rec: at byte"), std::string::npos) << r.out;
  // Another scene than the one recorded.
  r = run(replay + rec + " --scene " + kScenes + "/maze2d.xml");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("differs from the recorded session's"), std::string::npos) << r.out;
  // Not a record at all.
  r = run(replay + kScenes + "/maze2d.xml");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("not a session record"), std::string::npos) << r.out;
}

// Sessions that turn: an SE2 bar guided through its doorway by a torque (its worlds at the plan's
// heading cut) and an SE3 peg turned on the way (its worlds at each re-planned slice) replay with
// every force as the device was sent: a world's record carries its cut or slice.
TEST(Record, TurningSessionsReplayWithTheirWorldsAtTheirCutOrSlice) {
  const std::string turning = writeFile("record-turn.yaml",
                                        "steering_tau: 0.2\nwall_aversion: 1.0\n"
                                        "turn_at_s: 0.5\nturn_s: 1.0\nturn_yaw_deg: 8\n");
  const std::string steps = writeFile("record-turn-server.yaml", "slice_step_deg: 2\n");
  const struct {
    std::string scene, tag, device_options;
    std::vector<std::string> server_args;
    std::string operator_file;  // "": the tests' careful person
    int min_worlds;
  } cases[] = {
      {"doorway_se2.xml", "record-se2", "turning", {}, "", 1},  // the plan's heading cut
      // Re-planned slices; under a sanitizer the person's map at a new slice may come after the goal.
      {"peg_se3.xml", "record-se3", "gimbal", {"--config", steps}, turning, kSanitized ? 1 : 2},
  };
  for (const auto& k : cases) {
    Server s("udp", k.tag, 0, k.scene, false, k.server_args);
    ASSERT_TRUE(s.up) << s.proc->output();
    const std::string rec = (tempDir() / (k.tag + ".rec")).string(), report = reportPath(k.tag);
    std::vector<std::string> extra{
        "--device-options", k.device_options, "--until-goal", "--seconds", "60", "--record", rec, "--json", report};
    auto argv = clientArgs(s, extra);
    if (!k.operator_file.empty())
      std::replace(argv.begin(), argv.end(), kConfigs + "/operators/careful.yaml", k.operator_file);
    Process c(argv, (tempDir() / ("client-udp-" + k.tag + ".log")).string());
    ASSERT_EQ(c.wait(90), 0) << c.output();
    const auto j = readJson(report);
    ASSERT_TRUE(j["completed"].get<bool>()) << k.scene << j.dump(2);
    EXPECT_EQ(j["record"]["dropped_ticks"], 0) << j.dump(2);
    auto r = run(kBin + "/ariadne-replay " + rec + " --json - 2>/dev/null");
    ASSERT_EQ(r.exit_code, 0) << k.scene << ": " << r.out;
    const auto rj = nlohmann::json::parse(r.out);
    EXPECT_TRUE(rj["complete"].get<bool>()) << rj.dump(2);
    EXPECT_EQ(rj["mismatched"], 0) << k.scene << rj.dump(2);
    EXPECT_EQ(rj["max_difference_n"].get<double>(), 0.0) << rj.dump(2);
    EXPECT_GT(rj["compared"].get<int>(), 1000) << rj.dump(2);
    EXPECT_GE(rj["worlds"].get<int>(), k.min_worlds) << k.scene << rj.dump(2);
  }
}
