// The Table 1 experiment: guided methods reach the goal, the unguided operator collides sometimes,
// results repeat under a seed, 3-D scenes run, and the command line keeps its contract.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "ariadne/experiment/experiment.h"
#include "test_support.h"

using namespace ariadne;
using namespace ariadne::experiment;

namespace {
const std::string kScenes = ARIADNE_SCENE_DIR;
const std::string kBin = ARIADNE_BIN_DIR;

Experiment& maze() {
  static Experiment e(loadScene(kScenes + "/maze2d.xml"), ExperimentConfig{}, parseMethods("all"));
  return e;
}

// The papers' condition: obstacles are counted, not felt.
Experiment& paperMaze() {
  static Experiment e(
      loadScene(kScenes + "/maze2d.xml"),
      [] {
        ExperimentConfig c;
        c.contact = false;
        return c;
      }(),
      parseMethods("none"));
  return e;
}
}  // namespace

TEST(Experiment, GuidedMethodsReachTheGoalOnTheMaze) {
  for (Method m : {Method::Path, Method::Balls, Method::Channels})
    for (int k = 0; k < 3; ++k) {
      const TrialResult r = maze().run(m, k);
      EXPECT_TRUE(r.completed) << toString(m) << " trial " << k;
      EXPECT_GT(r.path_length_m, 1.0);  // the maze's way is about 2 m
      EXPECT_LE(r.peak_force_n, ExperimentConfig{}.device.caps.max_force + 1e-12);
      EXPECT_GT(r.peak_force_n, 0.0);
      EXPECT_EQ(r.samples, int(r.trajectory.size()));
    }
}

TEST(Experiment, UnguidedOperatorCollidesSometimesAndFeelsNoForce) {
  int collisions = 0;
  for (int k = 0; k < 5; ++k) {
    const TrialResult r = paperMaze().run(Method::None, k);
    collisions += r.collisions;
    EXPECT_EQ(r.peak_force_n, 0.0);
    if (r.collisions > 0) {
      EXPECT_GT(r.max_penetration_m, 0.0);
      EXPECT_FALSE(r.collision_marks.empty());
    }
  }
  EXPECT_GT(collisions, 0);
}

// With contact on (the default) the unguided person meets the walls and feels only them: a force
// is felt in exactly the trials that touch a wall, never beyond the device's limit.
TEST(Experiment, UnguidedOperatorWithContactTouchesTheWallsAndFeelsOnlyThem) {
  int collisions = 0;
  for (int k = 0; k < 5; ++k) {
    const TrialResult r = maze().run(Method::None, k);
    collisions += r.collisions;
    EXPECT_TRUE(r.completed) << "trial " << k;
    EXPECT_EQ(r.collisions > 0, r.peak_force_n > 0) << "trial " << k;
    EXPECT_LE(r.peak_force_n, ExperimentConfig{}.device.caps.max_force + 1e-12);
  }
  EXPECT_GT(collisions, 0);
}

// serpentine2d's twenty lanes, joined round the ends of thin walls: the person, unguided and
// held at a wall by contact, rounds each wall's end instead of pulling at the next lane through
// it, and completes. (Its target used to cut the corner into the wall, or run on in the next
// lane a wall's thickness away, and hold the hand against the wall until the time ran out.)
TEST(Experiment, UnguidedOperatorRoundsTheEndsOfThinWalls) {
  ExperimentConfig c;
  c.time_limit_s = 0;  // three times the person's own time along its route, as the command line's default
  Experiment e(loadScene(kScenes + "/serpentine2d.xml"), c, parseMethods("none"));
  for (int k = 0; k < 2; ++k) {
    const TrialResult r = e.run(Method::None, k);
    EXPECT_TRUE(r.completed) << "trial " << k << " of " << e.config().time_limit_s << " s";
    EXPECT_GT(r.path_length_m, 19.0) << "trial " << k;  // the route is 19.5 m
  }
}

// Guidance that keeps clearance, the person who sees every passage and contact on: every guided
// method reaches the goal without touching a wall, on the maze and through narrow2d's strips
// (8 and 12 mm wider than the robot). Seeded trials; a failure prints the method and trial.
TEST(Experiment, GuidedMethodsNeverCollideOnTheMazeOrThroughNarrowPassages) {
  static Experiment narrow(loadScene(kScenes + "/narrow2d.xml"), ExperimentConfig{}, parseMethods("all"));
  for (Experiment* e : {&maze(), &narrow})
    for (Method m : {Method::Path, Method::Balls, Method::Channels})
      for (int k = 0; k < 4; ++k) {
        const TrialResult r = e->run(m, k);
        EXPECT_TRUE(r.completed) << e->scene().name << " " << toString(m) << " trial " << k;
        EXPECT_EQ(r.collisions, 0) << e->scene().name << " " << toString(m) << " trial " << k;
      }
}

// narrow2d with its horizontal strip only 4 mm wider than the robot (C-free 4 mm for its centre,
// planned at max-depth 9), a scene not shipped: a guard that guidance holds a few millimetres
// from the walls on a scene nobody tuned for (the old field passed these three trials too; the
// field's own test, ClearanceField.*, is the one that tells them apart). Seeded trials; a
// failure prints the method and trial.
TEST(Experiment, GuidedMethodsNeverCollideInAStripFourMillimetresWiderThanTheRobot) {
  const Scene s = parseScene(R"(<scene name='narrow4mm' dim='2'><bounds min='0 0' max='1 1' z='0'/>
    <robot name='puck'><cylinder radius='0.02' length='0.05'/></robot>
    <obstacle name='west'><box size='0.2 0.5 0.2' xyz='0.1 0.5 0'/></obstacle>
    <obstacle name='south-east'><box size='0.748 0.228 0.2' xyz='0.626 0.364 0'/></obstacle>
    <obstacle name='north-west'><box size='0.548 0.228 0.2' xyz='0.474 0.636 0'/></obstacle>
    <obstacle name='east'><box size='0.2 0.274 0.2' xyz='0.9 0.613 0'/></obstacle>
    <query init='0.5 0.1' goal='0.5 0.9'/><planner max-depth='9'/></scene>)",
                             "narrow4mm");
  Experiment e(s, ExperimentConfig{}, {Method::Path, Method::Balls, Method::Channels});
  for (Method m : {Method::Path, Method::Balls, Method::Channels})
    for (int k = 0; k < 3; ++k) {
      const TrialResult r = e.run(m, k);
      EXPECT_TRUE(r.completed) << toString(m) << " trial " << k;
      EXPECT_EQ(r.collisions, 0) << toString(m) << " trial " << k;
    }
}

// Generated 3-D plates whose holes leave the ball's centre one radius of room each way (1.4 mm at
// the device for the smallest): the trials that grazed a hole's rim while the hand rose into it
// at up to 70 mm/s at the device, before the wall penalty read the clearance ahead at the speed
// the hand closes on the wall (GuidanceGains::tau_w). Seeded; a failure names the scene, seed,
// method and trial. (Three more such trials in 1,440 still graze: docs/results.md.)
TEST(Experiment, AHandRisingFastIntoAHoleIsBrakedBeforeItsRim) {
  struct Case {
    unsigned scene;
    std::uint64_t seed;
    Method method;
    int trial;
  };
  for (const Case& c : {Case{1, 1, Method::Channels, 1}, Case{5, 2, Method::Balls, 12}, Case{8, 1, Method::Path, 1},
                        Case{8, 2, Method::Channels, 2}}) {
    const int plates = int(c.scene % 3) + 1;
    const double radius = 0.02 + 0.01 * (c.scene % 4);
    ExperimentConfig cfg;
    cfg.seed = c.seed;
    Experiment e(parseScene(test::platesScene(c.scene, plates, 6, radius, 2.0), "plates.xml"), cfg, {c.method});
    const TrialResult r = e.run(c.method, c.trial);
    const std::string what = "plates " + std::to_string(c.scene) + ", seed " + std::to_string(c.seed) + ", " +
                             toString(c.method) + " trial " + std::to_string(c.trial);
    EXPECT_TRUE(r.completed) << what;
    EXPECT_EQ(r.collisions, 0) << what;
  }
}

TEST(Experiment, SameSeedAndTrialRepeatExactly) {
  const TrialResult a = maze().run(Method::Channels, 7), b = maze().run(Method::Channels, 7);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.collisions, b.collisions);
  EXPECT_EQ(a.path_length_m, b.path_length_m);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  EXPECT_EQ(a.trajectory.back(), b.trajectory.back());
  const TrialResult c = maze().run(Method::Channels, 8);
  EXPECT_NE(a.path_length_m, c.path_length_m);
}

TEST(Experiment, SummaryCountsFailuresAndAveragesCompletedTrials) {
  TrialResult ok, failed;
  ok.completed = true;
  ok.time_s = 4;
  ok.collisions = 1;
  ok.samples = 120;
  ok.path_length_m = 2;
  ok.peak_force_n = 1.5;
  failed.time_s = 60;
  failed.collisions = 3;
  failed.max_penetration_m = 0.004;
  const MethodSummary s = summarize(Method::Balls, {ok, failed, ok});
  EXPECT_EQ(s.trials, 3);
  EXPECT_NEAR(s.success_rate, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.collisions.mean, 5.0 / 3.0, 1e-12);
  EXPECT_NEAR(s.collisions.sd, std::sqrt(((1 - 5.0 / 3) * (1 - 5.0 / 3) * 2 + (3 - 5.0 / 3) * (3 - 5.0 / 3)) / 2),
              1e-12);
  EXPECT_EQ(s.time_s.mean, 4.0);  // the failed trial's 60 s is not a completion time
  EXPECT_EQ(s.max_penetration_m, 0.004);
  EXPECT_EQ(s.peak_force_n, 1.5);
}

TEST(Experiment, ExitDepthOfAKnownOverlap) {
  // A 0.02 radius cylinder whose centre is 0.005 inside a wall face: it must move 0.025 to be free.
  const Scene s = parseScene(R"(<scene name='wall' dim='2'><bounds min='0 0' max='1 1' z='0'/>
    <robot name='r'><cylinder radius='0.02' length='0.05'/></robot>
    <obstacle name='w'><box size='0.2 1 0.2' xyz='0.6 0.5 0'/></obstacle>
    <query init='0.1 0.5' goal='0.9 0.9'/></scene>)",
                             "inline");
  CollisionChecker check(s);
  const double d = exitDepth(check, Vec3(0.505, 0.5, 0), exitDirections(2), 0.0025, 1e-6);
  EXPECT_NEAR(d, 0.025, 1e-5);
  EXPECT_EQ(exitDepth(check, Vec3(0.2, 0.5, 0), exitDirections(2), 0.0025, 1e-6), 0.0);
}

TEST(Experiment, RunsOnA3DScene) {
  Experiment e(loadScene(kScenes + "/hole3d.xml"), ExperimentConfig{}, {Method::Channels});
  const TrialResult r = e.run(Method::Channels, 0);
  EXPECT_TRUE(r.completed);
  EXPECT_GT(r.path_length_m, 0.5);
}

// Table 1's claim on the 3-D scene where local channels are closest to losing it: 20 seeded
// trials, contact on, every guided method succeeds without a collision and channels take at most
// 5 % longer than the fastest (simulated time: the figures do not depend on the machine).
TEST(Experiment, OnHole3dLocalChannelsAreWithinFivePercentOfTheFastestGuidedMethod) {
  const std::vector<Method> guided{Method::Path, Method::Balls, Method::Channels};
  Experiment e(loadScene(kScenes + "/hole3d.xml"), ExperimentConfig{}, guided);
  double fastest = INFINITY, channels = 0;
  for (Method m : guided) {
    std::vector<TrialResult> trials;
    for (int k = 0; k < 20; ++k) trials.push_back(e.run(m, k));
    const MethodSummary s = summarize(m, trials);
    EXPECT_EQ(s.success_rate, 1.0) << toString(m);
    EXPECT_EQ(s.collisions.mean, 0.0) << toString(m);
    fastest = std::min(fastest, s.time_s.mean);
    if (m == Method::Channels) channels = s.time_s.mean;
  }
  EXPECT_LE(channels, 1.05 * fastest) << "channels " << channels << " s, the fastest " << fastest << " s";
}

TEST(ExperimentCli, JsonHasTheContractKeysAndSvgDrawsEveryMethod) {
  const std::string svg = (test::tempDir() / "exp.svg").string();
  const std::string trace = (test::tempDir() / "exp-trace.csv").string();
  const auto r = test::run(kBin + "/ariadne-experiment " + kScenes +
                           "/corridor2d.xml --method all --trials 2 --seed 3 --json - --svg " + svg + " --trace " +
                           trace + " 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["results"].size(), 4u);
  const char* keys[] = {"method",      "trials",       "success_rate",       "collisions_mean",
                        "time_mean_s", "samples_mean", "path_length_mean_m", "max_penetration_m",
                        "peak_force_n"};
  // Each trial's own record beside the averages: the averages are its means.
  const char* trialKeys[] = {"trial",         "completed",         "collisions",   "time_s", "samples",
                             "path_length_m", "max_penetration_m", "peak_force_n", "end",    "collision_marks"};
  for (const auto& row : j["results"]) {
    for (const char* k : keys) EXPECT_TRUE(row.contains(k)) << k;
    EXPECT_EQ(row["trials"], 2);
    ASSERT_EQ(row["per_trial"].size(), 2u) << row["method"];
    double collisions = 0;
    for (const auto& t : row["per_trial"]) {
      for (const char* k : trialKeys) EXPECT_TRUE(t.contains(k)) << k;
      EXPECT_EQ(t["collision_marks"].size(), t["collisions"].get<std::size_t>()) << row["method"];
      EXPECT_EQ(t["end"].size(), 2u);
      collisions += t["collisions"].get<double>();
    }
    EXPECT_DOUBLE_EQ(row["collisions_mean"].get<double>(), collisions / 2) << row["method"];
    EXPECT_EQ(row["per_trial"][1]["trial"], 1);
  }
  EXPECT_EQ(j["results"][0]["method"], "none");
  EXPECT_EQ(j["results"][3]["method"], "channels");
  // The trace: a header, then each trial's logged samples (all but the one taken at the goal).
  std::ifstream csv(trace);
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line.rfind("method,trial,t_s,x,y,z,fx,fy,fz,state,device_x,device_y,device_z,goal_x", 0), 0u) << line;
  std::size_t rows = 0, samples = 0, trials = 0, channel_rows = 0, leading = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::stringstream row(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(row, cell, ',')) cells.push_back(cell);
    ASSERT_EQ(cells.size(), 28u) << line;
    double parts = 0;  // |goal| + |channel| + |repulsion| + |damping| + |wall|, x and y
    for (std::size_t k = 13; k < 28; ++k) parts += std::fabs(std::stod(cells[k]));
    if (cells[0] == "none") {
      EXPECT_EQ(parts, 0.0) << "unguided, yet a guiding force: " << line;
    }
    if (cells[0] == "channels") {
      ++channel_rows;
      leading += std::stod(cells[13]) != 0 || std::stod(cells[14]) != 0;  // F_g leads on
    }
  }
  EXPECT_GT(leading, channel_rows / 2) << "F_g led on in " << leading << " of " << channel_rows << " rows";
  for (const auto& row : j["results"])
    for (const auto& t : row["per_trial"]) {
      samples += t["samples"].get<std::size_t>();
      ++trials;
    }
  EXPECT_LE(rows, samples);
  EXPECT_GE(rows, samples - trials);
  std::ifstream in(svg);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Without Guidance"), std::string::npos);
  EXPECT_NE(text.find("Local Channels &amp; Local Paths"), std::string::npos);
}

// scripts/plots.py draws Table 1 from the experiment's JSON: a PNG, and exit 2 naming a file that
// is not an experiment report.
TEST(ExperimentCli, PlotsDrawTable1FromTheJson) {
  const std::string json = (test::tempDir() / "plot.json").string(), png = (test::tempDir() / "plot.png").string();
  const std::string plots = "/usr/bin/python3 " + kScenes + "/../../scripts/plots.py table1 ";
  ASSERT_EQ(test::run(kBin + "/ariadne-experiment " + kScenes + "/corridor2d.xml --trials 2 --json " + json +
                      " >/dev/null 2>&1")
                .exit_code,
            0);
  auto r = test::run(plots + png + " " + json);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::ifstream in(png, std::ios::binary);
  char magic[4] = {};
  in.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  r = test::run(plots + png + " " + kScenes + "/corridor2d.xml");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("corridor2d.xml"), std::string::npos) << r.out;
}

// scripts/plots.py draws the loop's lateness from ariadne-loopbench's JSON beside cyclictest's
// histogram (the lines `cyclictest -h` prints: bin in µs, count), as scripts/bench_loop.sh keeps them.
TEST(ExperimentCli, PlotsDrawTheLoopsLatenessBesideCyclictest) {
  const auto dir = test::tempDir() / "loop-plot";
  std::filesystem::create_directories(dir);
  ASSERT_EQ(
      test::run(kBin + "/ariadne-loopbench --seconds 0.5 > " + (dir / "loop.json").string() + " 2>/dev/null").exit_code,
      0);
  std::ifstream in(dir / "loop.json");
  const auto loop = nlohmann::json::parse(in);
  double binned = 0;
  for (const auto& b : loop["lateness_bins_us"]) binned += b[1].get<double>();
  EXPECT_EQ(binned, loop["ticks"].get<double>());
  std::ofstream(dir / "cyclic.txt") << "# Histogram\n000010 000004\n000011 000990\n000045 000006\n# Total: 1000\n";
  const std::string plots = "/usr/bin/python3 " + kScenes + "/../../scripts/plots.py lateness ";
  const std::string png = (dir / "lateness.png").string();
  auto r = test::run(plots + png + " " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::ifstream pngIn(png, std::ios::binary);
  char magic[4] = {};
  pngIn.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  std::ofstream(dir / "cyclic.txt") << "not a histogram\n";
  r = test::run(plots + png + " " + dir.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("cyclic.txt"), std::string::npos) << r.out;
}

TEST(ExperimentCli, PrintsATableShapedLikeTable1) {
  const auto r = test::run(kBin + "/ariadne-experiment " + kScenes + "/corridor2d.xml --method channels --trials 2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("Num. Collisions"), std::string::npos);
  EXPECT_NE(r.out.find("Local Channels & Local Paths"), std::string::npos);
}

TEST(ExperimentCli, BadInputIsExit2WithWhereAndWhat) {
  auto r = test::run(kBin + "/ariadne-experiment " + kScenes + "/maze2d.xml --method fastest");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("unknown method 'fastest'"), std::string::npos) << r.out;
  r = test::run(kBin + "/ariadne-experiment " + kScenes + "/maze2d.xml --trials 0");
  EXPECT_EQ(r.exit_code, 2);
  r = test::run(kBin + "/ariadne-experiment " + kScenes + "/maze2d.xml --wall-reach -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--wall-reach"), std::string::npos) << r.out;
  r = test::run(kBin + "/ariadne-experiment " + kScenes + "/maze2d.xml --local-paths sideways");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--local-paths"), std::string::npos) << r.out;
  r = test::run(kBin + "/ariadne-experiment " + kScenes + "/maze2d.xml --contact maybe");
  EXPECT_EQ(r.exit_code, 2);
  const std::string bad = test::writeFile(
      "bad_exp.xml",
      "<scene name='x' dim='2'>\n<bounds min='0 0' max='1'/>\n<robot name='r'><sphere radius='0.1'/></robot>\n<query init='0.2 0.2' goal='0.8 0.8'/>\n</scene>\n");
  r = test::run(kBin + "/ariadne-experiment " + bad);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("bad_exp.xml:2"), std::string::npos) << r.out;
}

TEST(ExperimentCli, NoChannelIsExit3ButUnguidedStillRuns) {
  auto r = test::run(kBin + "/ariadne-experiment " + kScenes + "/blocked2d.xml --method channels --trials 1");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("no solution channel"), std::string::npos) << r.out;
  r = test::run(kBin + "/ariadne-experiment " + kScenes + "/blocked2d.xml --method none --trials 1 --time-limit 5");
  EXPECT_EQ(r.exit_code, 0) << r.out;
}

// A plate a new user might write (tests/data/plates/cube_r3.xml): a 6 cm cube (R3) through a
// square hole of 8 cm, 2 cm to spare (1.4 mm at the device), off the grid's middle. Local
// channels lead the hand up into the hole: every one of 20 seeded trials completes, at most one
// grazes a rim (trial 9 does, entering; 1 of 100 with seed 1, 0 of 100 with seed 2), and the
// median time is within a quarter of balls'. Before local channels gave the wall penalty their
// local path's nearest point as the aim, both rims pushed the hand back from the mouth (a column
// narrower than twice the reach) and channels took about nine times as long; before the field
// kept its parts' planes, a third of the trials collided.
TEST(Experiment, OnAPlateAFewMillimetresWiderThanTheCubeLocalChannelsLeadInAboutAsFastAsBalls) {
  const Scene scene = loadScene(ARIADNE_SOURCE_DIR "/tests/data/plates/cube_r3.xml");
  Experiment e(scene, ExperimentConfig{}, parseMethods("channels"));
  Experiment b(scene, ExperimentConfig{}, parseMethods("balls"));
  std::vector<double> channels, balls;
  int grazed = 0;
  std::ostringstream where;
  for (int k = 0; k < 20; ++k) {
    const TrialResult c = e.run(Method::Channels, k);
    EXPECT_TRUE(c.completed) << "trial " << k;
    if (c.collisions > 0) {
      ++grazed;
      where << " trial " << k << " at " << c.collision_marks.front().transpose() << ";";
    }
    channels.push_back(c.time_s);
    balls.push_back(b.run(Method::Balls, k).time_s);
  }
  auto median = [](std::vector<double> t) {
    std::nth_element(t.begin(), t.begin() + long(t.size() / 2), t.end());
    return t[t.size() / 2];
  };
  EXPECT_LE(grazed, 1) << "grazed in" << where.str();
  EXPECT_LT(median(channels), 1.25 * median(balls))
      << "channels " << median(channels) << " s, balls " << median(balls) << " s (medians)";
}

// peg_se3 (space SE3): the hand holds the peg upright, init's orientation, and the planner plans
// that slice; it then passes the hole's C-free 40 mm (2.8 mm at the device) rising. 50 seeded
// trials a method: every guided trial completes and at most 1 of 50 grazes the hole's rim (none
// of these 50 does; in 600, seeds 1-3, local channels graze 2, the others none: the clearance
// field sees the rim, docs/guidance.md), while the unguided person, who feels nothing, grazes in
// most. A failure names the trials that grazed and where.
TEST(Experiment, ThePegIsGuidedThroughItsHoleUprightAndRarelyGrazesItsRimWhileUnguidedMostlyDoes) {
  Experiment e(loadScene(kScenes + "/peg_se3.xml"), ExperimentConfig{}, parseMethods("all"));
  for (Method m : {Method::Path, Method::Balls, Method::Channels}) {
    std::ostringstream grazed;
    int count = 0;
    for (int k = 0; k < 50; ++k) {
      const TrialResult r = e.run(m, k);
      EXPECT_TRUE(r.completed) << toString(m) << " trial " << k;
      if (r.collisions == 0) continue;
      ++count;
      grazed << " trial " << k << " at " << r.collision_marks.front().transpose() << ";";
    }
    EXPECT_LE(count, 1) << toString(m) << " grazed in" << grazed.str();
  }
  int unguided = 0;
  for (int k = 0; k < 50; ++k) unguided += e.run(Method::None, k).collisions > 0;
  EXPECT_GT(unguided, 25);
}
