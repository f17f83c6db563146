// ariadne-plan as a user runs it: a real process, real files, exit codes and messages.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "test_support.h"

using ariadne::test::run;
using ariadne::test::writeFile;

namespace {

const std::string kPlan = std::string(ARIADNE_BIN_DIR) + "/ariadne-plan";
const std::string kScenes = ARIADNE_SCENE_DIR;

std::string sceneText(const std::string& body) {
  return "<scene name='cli' dim='2'>\n <bounds min='0 0' max='1 1' z='0'/>\n" + body + "</scene>\n";
}
const std::string kRobot = " <robot name='r'><sphere radius='0.04'/></robot>\n";
const std::string kWall = " <obstacle name='w'><box size='0.2 0.2 0.2' xyz='0.5 0.5 0'/></obstacle>\n";

}  // namespace

class ShippedScene : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedScene, PlansWithAChannelAndWritesJsonAndSvg) {
  const std::string scene = kScenes + "/" + GetParam();
  const std::string json = (ariadne::test::tempDir() / (std::string(GetParam()) + ".json")).string();
  const std::string svg = (ariadne::test::tempDir() / (std::string(GetParam()) + ".svg")).string();
  auto r = run(kPlan + " " + scene + " --json " + json + " --svg " + svg);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("channel:"), std::string::npos) << r.out;
  nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
  for (const char* key : {"scene", "dim", "cells", "cells_free", "cells_mixed", "cells_obstacle", "samples",
                          "collision_checks", "hf_iterations", "plan_ms", "channel_found", "channel"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["channel_found"].get<bool>());
  ASSERT_GE(j["channel"].size(), 2u);
  double last = 1e300;
  for (const auto& c : j["channel"]) {
    EXPECT_EQ(c["center"].size(), j["dim"].get<std::size_t>());
    for (const char* key : {"size", "potential", "transparency"}) EXPECT_TRUE(c.contains(key)) << key;
    EXPECT_LT(c["potential"].get<double>(), last);
    last = c["potential"].get<double>();
  }
  EXPECT_EQ(j["stalled_cells"].get<int>(), 0);
  std::ifstream in(svg);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("polyline"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Cli, ShippedScene,
                         ::testing::Values("corridor2d.xml", "maze2d.xml", "serpentine2d.xml", "hole3d.xml"),
                         [](const auto& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('.'));
                         });

TEST(PlanCli, JsonToStdoutIsParseable) {
  auto r = run(kPlan + " " + kScenes + "/corridor2d.xml --json - 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0);
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scene"], "corridor2d");
}

// --refine: auto (the default) refines hole3d along the channel and plans maze2d whole; full and
// channel force one or the other, and the JSON names the one in use; anything else is refused.
TEST(PlanCli, RefineAutoIsAlongTheChannelIn3DAndFullIn2D) {
  auto refineOf = [](const std::string& args) {
    auto r = run(kPlan + " " + args + " --json - 2>/dev/null");
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.out;
    const auto j = nlohmann::json::parse(r.out, nullptr, false);
    return j.is_discarded() ? std::string("unparseable") : j["refine"].get<std::string>();
  };
  EXPECT_EQ(refineOf(kScenes + "/hole3d.xml"), "channel");
  EXPECT_EQ(refineOf(kScenes + "/maze2d.xml"), "full");
  EXPECT_EQ(refineOf(kScenes + "/hole3d.xml --refine auto"), "channel");
  EXPECT_EQ(refineOf(kScenes + "/hole3d.xml --refine full"), "full");
  EXPECT_EQ(refineOf(kScenes + "/maze2d.xml --refine channel"), "channel");
  auto bad = run(kPlan + " " + kScenes + "/maze2d.xml --refine lazy 2>&1");
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--refine"), std::string::npos) << bad.out;
}

TEST(PlanCli, GoalOverride) {
  const std::string s = writeFile("cli/goal.xml",
                                  sceneText(kRobot + kWall + " <query init='0.1 0.1' goal='0.9 0.9'/>\n"));
  auto r = run(kPlan + " " + s + " --goal 0.9 0.1 --json -");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  EXPECT_DOUBLE_EQ(j["goal"][1].get<double>(), 0.1);
  auto wrong = run(kPlan + " " + s + " --goal 0.9 0.1 0.5");
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.out.find("expected 2 numbers"), std::string::npos) << wrong.out;
  auto inWall = run(kPlan + " " + s + " --goal 0.5 0.5");
  EXPECT_EQ(inWall.exit_code, 2);
  EXPECT_NE(inWall.out.find("goal (0.5, 0.5) is in collision"), std::string::npos) << inWall.out;
  EXPECT_NE(inWall.out.find("goal.xml:5:"), std::string::npos) << inWall.out;
}

TEST(PlanCli, NoFreeChannelExitsThree) {
  auto r = run(kPlan + " " + kScenes + "/blocked2d.xml");
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("no channel"), std::string::npos) << r.out;
}

struct BadInput {
  const char* name;
  std::string xml;
  const char* expected;  // in the message, after "file:line:"
};

TEST(PlanCli, EveryBadInputIsAClearErrorWithExitTwo) {
  const std::string q = " <query init='0.1 0.1' goal='0.9 0.9'/>\n";
  const std::vector<BadInput> cases = {
      {"malformed", "<scene name='x' dim='2'>\n<bounds min='0 0' max='1 1'\n</scene>", "malformed XML"},
      {"norobot", sceneText(kWall + q), "no <robot>"},
      {"shape", sceneText(" <robot name='r'><torus radius='1'/></robot>\n" + q), "unknown shape <torus>"},
      {"number", sceneText(" <robot name='r'><sphere radius='0.0x4'/></robot>\n" + q),
       "'0.0x4' is not a finite number"},
      {"mesh", sceneText(kRobot + " <obstacle name='m'><mesh file='missing.stl'/></obstacle>\n" + q),
       "cannot open mesh file"},
      {"outside", sceneText(kRobot + " <query init='0.1 1.1' goal='0.9 0.9'/>\n"), "'init' lies outside"},
      {"collision", sceneText(kRobot + kWall + " <query init='0.5 0.5' goal='0.9 0.9'/>\n"),
       "init (0.5, 0.5) is in collision"},
      {"dim", "<scene name='x' dim='7'>\n</scene>", "unknown dim '7'"},
      {"depth", sceneText(kRobot + q + " <planner max-depth='30'/>\n"), "would not fit in memory"},
      {"device", sceneText(kRobot + " <obstacle name='m'><mesh file='/dev/zero'/></obstacle>\n" + q),
       "/dev/zero: not a regular file (a character device)"},
  };
  for (const auto& c : cases) {
    const std::string path = writeFile(std::string("cli/bad-") + c.name + ".xml", c.xml);
    auto r = run(kPlan + " " + path);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.out;
    EXPECT_NE(r.out.find(path + ":"), std::string::npos) << c.name << " should name the file: " << r.out;
    EXPECT_NE(r.out.find(c.expected), std::string::npos) << c.name << ": " << r.out;
    EXPECT_EQ(r.out.find("terminate called"), std::string::npos) << c.name << " crashed: " << r.out;
  }
  auto missing = run(kPlan + " /nonexistent/scene.xml");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.out.find("cannot open scene file"), std::string::npos) << missing.out;
  auto usage = run(kPlan);
  EXPECT_EQ(usage.exit_code, 2) << usage.out;
  const std::string dir = (ariadne::test::tempDir() / "cli" / "dir.xml").string();
  std::filesystem::create_directories(dir);
  auto directory = run(kPlan + " " + dir);
  EXPECT_EQ(directory.exit_code, 2);
  EXPECT_NE(directory.out.find(dir + ": not a regular file (a directory)"), std::string::npos) << directory.out;
}

// The server's own files, refused before it binds anything: a settings file that is no file, key and scene.
TEST(ServerCli, SettingsKeyAndSceneFilesAreStrict) {
  // `timeout`: a server that accepted one of these would otherwise serve on.
  const std::string bin = "timeout 20 " + std::string(ARIADNE_BIN_DIR) + "/ariadne-server ";
  const std::string server = bin + "--scene " + kScenes + "/maze2d.xml ";
  // The settings file's own rules (keys twice, counts, ranges): SplitSystemConfig.*.
  auto r = run(server + "--insecure --config /dev/zero");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("/dev/zero: not a regular file"), std::string::npos) << r.out;
  const std::string key = writeFile("cli/open.key", std::string(64, 'e') + "\n");
  std::filesystem::permissions(key, std::filesystem::perms(0644));
  r = run(server + "--key-file " + key);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find(key + ": permissions 0644 are too open"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("chmod 600 " + key), std::string::npos) << r.out;
  r = run(bin + "--insecure --scene " + ariadne::test::tempDir().string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("not a regular file (a directory)"), std::string::npos) << r.out;
}

// The spaces that turn (docs/scenes.md): ariadne-plan names them and plans them, the tools that
// guide refuse what they cannot serve yet, by name (here and not in test_se2/test_se3, whose
// planner runs under ThreadSanitizer without these tools).
namespace {
const std::string kBin = ARIADNE_BIN_DIR;

// ariadne-plan SCENE --json FILE: its output, exit code and the JSON (null when it wrote none).
struct PlanRun {
  ariadne::test::RunResult run;
  nlohmann::json json;
};
PlanRun planJson(const std::string& scene, const std::string& tag) {
  const auto out = ariadne::test::tempDir() / (tag + ".json");
  PlanRun r{ariadne::test::run(kBin + "/ariadne-plan " + scene + " --json " + out.string()), nullptr};
  if (r.run.exit_code == 0) {
    std::ifstream in(out);
    r.json = nlohmann::json::parse(in);
  }
  return r;
}
}  // namespace

TEST(PlanCli, Se2PlanWritesTheSpaceAndTheExperimentGuidesIt) {
  const std::string scene = kScenes + "/doorway_se2.xml";
  const auto [plan, j] = planJson(scene, "se2");
  ASSERT_EQ(plan.exit_code, 0) << plan.out;
  EXPECT_NE(plan.out.find("(SE2, max-depth 7)"), std::string::npos) << plan.out;
  EXPECT_EQ(j["space"], "SE2");
  EXPECT_EQ(j["dim"], 3);
  EXPECT_EQ(j["init"].size(), 3u);
  EXPECT_GT(j["channel"].size(), 10u);
  const auto goal = ariadne::test::run(kBin + "/ariadne-plan " + scene + " --goal 0.75 0.5 0");
  EXPECT_EQ(goal.exit_code, 0) << goal.out;
  const auto ex = ariadne::test::run(kBin + "/ariadne-experiment --trials 1 --method channels --json - " + scene);
  ASSERT_EQ(ex.exit_code, 0) << ex.out;
  const std::string json = ex.out.substr(ex.out.find('{'));
  const auto ej = nlohmann::json::parse(json);
  EXPECT_EQ(ej["space"], "SE2");
  EXPECT_EQ(ej["torque"], true);
  EXPECT_EQ(ej["results"][0]["success_rate"], 1.0);
  EXPECT_NE(ex.out.find("space SE2: the stylus's yaw turns the robot"), std::string::npos) << ex.out;
}

TEST(PlanCli, Se3PlanTakesAnOrientationAndTheExperimentGuidesTheSlice) {
  const std::string scene = kScenes + "/peg_se3.xml";
  const auto [up, j] = planJson(scene, "se3");
  ASSERT_EQ(up.exit_code, 0) << up.out;
  EXPECT_NE(up.out.find("SE3 slice at 0 1.5708 0"), std::string::npos) << up.out;
  EXPECT_EQ(j["space"], "SE3");
  EXPECT_EQ(j["orientation"], nlohmann::json::array({0.0, 1.570796, 0.0}));
  const auto lying = ariadne::test::run(kBin + "/ariadne-plan " + scene + " --orientation 0 0 0");
  EXPECT_EQ(lying.exit_code, 3) << lying.out;
  const auto r3 = ariadne::test::run(kBin + "/ariadne-plan " + kScenes + "/hole3d.xml --orientation 0 0 0");
  EXPECT_EQ(r3.exit_code, 2) << r3.out;
  EXPECT_NE(r3.out.find("only an SE3 scene"), std::string::npos) << r3.out;
  // The experiment guides the slice of init's orientation (the server serves SE3 by slices:
  // test_split's SplitSystem.APegTurnedOnTheWay...).
  const auto ex = ariadne::test::run(kBin + "/ariadne-experiment --trials 1 --method channels " + scene);
  EXPECT_EQ(ex.exit_code, 0) << ex.out;
  EXPECT_NE(ex.out.find("space SE3: the hand holds init's orientation"), std::string::npos) << ex.out;
}
