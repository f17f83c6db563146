// Kautham's problem files (tests/data/kautham, written here in Kautham's format): a <Problem>
// with URDF robots and obstacles whose models are Open Inventor (Coin3D), PLY (assimp) and URDF
// primitives, init and goal through a controls file, models found as Kautham finds them; what is
// not supported is refused naming the file, line and element.
#include <gtest/gtest.h>

#include <fstream>

#include "ariadne/common/collision.h"
#include "ariadne/common/error.h"
#include "ariadne/kautham/problem.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/roadmap.h"
#include "test_support.h"

using namespace ariadne;

namespace {

const std::string kData = ARIADNE_SOURCE_DIR "/tests/data/kautham";

// A problem written into a temporary folder whose models are the test data's (--models).
std::string writeProblem(const std::string& name, const std::string& xml) {
  const auto dir = test::tempDir() / "kautham" / name;
  std::filesystem::create_directories(dir / "controls");
  std::filesystem::copy_file(kData + "/problems/R2/controls/puck_R2.cntr", dir / "controls/puck_R2.cntr",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "problem.xml") << xml;
  return (dir / "problem.xml").string();
}

std::string problemWith(const std::string& robot, const std::string& limits, const std::string& query,
                        const std::string& obstacle = "obstacles/wall.urdf") {
  return "<Problem name='p'>\n<Robot robot='" + robot + "'>" + limits + "</Robot>\n<Obstacle obstacle='" + obstacle +
         "'/>\n<Controls robot='controls/puck_R2.cntr'/>\n"
         "<Planner><Queries><Query>" +
         query + "</Query></Queries></Planner>\n</Problem>\n";
}

const std::string kLimits = "<Limits name='X' min='0' max='1'/><Limits name='Y' min='0' max='1'/>";
const std::string kQuery = "<Init>0.2 0.2</Init><Goal>0.8 0.2</Goal>";

std::string errorOf(const std::string& path, const std::vector<std::string>& models = {kData + "/models"}) {
  try {
    kautham::loadAnyScene(path, models);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Kautham, AnR2ProblemLoadsAsTheSceneKauthamMeansAndPlans) {
  const Scene s = kautham::loadAnyScene(kData + "/problems/R2/puck_wall_R2.xml");
  EXPECT_EQ(s.name, "puck_wall_R2");
  ASSERT_EQ(s.dim, 2);
  EXPECT_EQ(s.lo.head(2), Eigen::Vector2d(0, 0));
  EXPECT_EQ(s.hi.head(2), Eigen::Vector2d(1, 1));
  EXPECT_DOUBLE_EQ(s.lo.z(), 0.02);  // the robot's <Home> height
  EXPECT_NEAR((s.init - Eigen::Vector3d(0.2, 0.2, 0.02)).norm(), 0, 1e-12);
  EXPECT_NEAR((s.goal - Eigen::Vector3d(0.8, 0.2, 0.02)).norm(), 0, 1e-12);
  // The robot: the Inventor cube (12 triangles); the obstacles: the Inventor wall, and the post
  // (a URDF cylinder) with the PLY block on its fixed joint.
  ASSERT_EQ(s.robot.shapes.size(), 1u);
  EXPECT_EQ(s.robot.shapes[0].mesh.triangles.size(), 12u);
  ASSERT_EQ(s.obstacles.size(), 2u);
  ASSERT_EQ(s.obstacles[1].shapes.size(), 2u);
  EXPECT_EQ(s.obstacles[1].shapes[0].kind, Shape::Kind::Cylinder);
  EXPECT_EQ(s.obstacles[1].shapes[1].kind, Shape::Kind::Mesh);
  EXPECT_NE(s.warnings.size(), 0u) << "the HFPlanner parameters are not said to be unused";
  // Where the geometry is, by hand: the wall x 0.45-0.55, y 0-0.7; the post at (0.2, 0.8), r 0.05;
  // the block x 0.75-0.85, y 0.4-0.5; the robot a 0.04 cube.
  CollisionChecker c(s);
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d(0.5, 0.3, 0.02)));
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d(0.44, 0.3, 0.02)));    // the robot's side overlaps the wall
  EXPECT_FALSE(c.inCollision(Eigen::Vector3d(0.42, 0.75, 0.02)));  // over the wall's end
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d(0.2, 0.86, 0.02)));    // the post
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d(0.8, 0.45, 0.02)));    // the block
  EXPECT_FALSE(c.inCollision(Eigen::Vector3d(0.8, 0.3, 0.02)));
  EXPECT_FALSE(c.inCollision(s.init));
  EXPECT_FALSE(c.inCollision(s.goal));
  planner::KauthamPlanner p(s);
  ASSERT_EQ(p.solve(), planner::PlanStatus::Solved) << p.message();
}

TEST(Kautham, AnR3ProblemMapsInitAndGoalThroughWeightsAndOffsetsAndFindsModelsWhereAsked) {
  const std::string path = kData + "/problems/R3/puck_wall_R3.xml";
  // Its robot's model is only in extra/: without --models the lookup says where it looked.
  const std::string e = errorOf(path, {});
  EXPECT_NE(e.find("robots/puck3.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  EXPECT_NE(e.find("models/robots/puck3.urdf"), std::string::npos) << e;
  const Scene s = kautham::loadAnyScene(path, {kData + "/extra"});
  ASSERT_EQ(s.dim, 3);
  // y: offset 0.25 + weight 0.5 * (0.9 - 0.5) = 0.45; z: 0.5 of [0, 0.4].
  EXPECT_NEAR((s.init - Eigen::Vector3d(0.2, 0.45, 0.2)).norm(), 0, 1e-12);
  EXPECT_NEAR((s.goal - Eigen::Vector3d(0.8, 0.45, 0.2)).norm(), 0, 1e-12);
  planner::KauthamPlanner p(s);
  EXPECT_EQ(p.solve(), planner::PlanStatus::Solved) << p.message();
}

TEST(Kautham, WhatIsNotSupportedIsRefusedNamingFileLineAndElement) {
  struct Case {
    std::string name, xml, expect;
  };
  const std::vector<Case> cases{
      {"joints", problemWith("robots/arm.urdf", kLimits, kQuery), "<joint name=\"elbow\">: robots with joints"},
      {"count", problemWith("robots/puck.urdf", kLimits, "<Init>0.2</Init><Goal>0.8 0.2</Goal>"),
       "problem.xml:5: <Init>: 1 values for 2 controls"},
      {"outside", problemWith("robots/puck.urdf", kLimits, "<Init>0.2 1.5</Init><Goal>0.8 0.2</Goal>"),
       "<Init>: the controls place the robot outside its <Limits>"},
      {"nolimits", problemWith("robots/puck.urdf", "<Limits name='X' min='0' max='1'/>", kQuery),
       "move it along Y, which has no <Limits>"},
      {"badlimits", problemWith("robots/puck.urdf", "<Limits name='Q' min='0' max='1'/>", kQuery),
       "problem.xml:2: <Limits name=\"Q\">: expected X, Y or Z"},
      {"missing", problemWith("robots/none.urdf", kLimits, kQuery), "<Robot robot=\"robots/none.urdf\">: not found"},
      {"notnumber", problemWith("robots/puck.urdf", kLimits, "<Init>0.2 zero</Init><Goal>0.8 0.2</Goal>"),
       "'zero' is not a number"},
      {"malformed", "<Problem><Robot", "malformed XML"},
      {"noscale", problemWith("robots/puck.urdf' scale='0", kLimits, kQuery),
       "problem.xml:2: <Robot> attribute 'scale': '0' must be greater than 0"},
      {"mirrored", problemWith("robots/puck.urdf", kLimits, kQuery, "obstacles/wall.urdf' scale='-1"),
       "<Obstacle> attribute 'scale': '-1' must be greater than 0"},
  };
  for (const auto& c : cases) {
    const std::string e = errorOf(writeProblem(c.name, c.xml));
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.name << ": " << e;
  }
  // A control of the orientation: rotations are for later.
  const auto dir = test::tempDir() / "kautham" / "rotation";
  std::filesystem::create_directories(dir / "controls");
  std::ofstream(dir / "controls/puck_R2.cntr")
      << "<ControlSet>\n<Control name='a'><DOF name='puck/X' value='1'/></Control>\n"
         "<Control name='b'><DOF name='puck/X1' value='1'/></Control>\n</ControlSet>\n";
  std::ofstream(dir / "problem.xml") << problemWith("robots/puck.urdf", kLimits, kQuery);
  const std::string e = errorOf((dir / "problem.xml").string());
  EXPECT_NE(e.find("puck_R2.cntr:3: <DOF name=\"puck/X1\">: a control of the orientation"), std::string::npos) << e;
  // A model whose bytes are no Inventor file.
  const auto bad = test::tempDir() / "kautham" / "badmodel";
  std::filesystem::create_directories(bad / "robots");
  std::ofstream(bad / "robots/puck.urdf") << "<robot name='puck'><link name='base'><collision><geometry>"
                                             "<mesh filename='puck.iv'/></geometry></collision></link></robot>";
  std::ofstream(bad / "robots/puck.iv") << "this is not Inventor\n";
  const std::string m = errorOf(writeProblem("badmodel", problemWith("robots/puck.urdf", kLimits, kQuery)),
                                {bad.string(), kData + "/models"});
  EXPECT_NE(m.find("puck.iv"), std::string::npos) << m;
  EXPECT_NE(m.find("<link name=\"base\">"), std::string::npos) << m;
  // An Inventor model that would have Coin3D read another file itself is refused.
  std::ofstream(bad / "robots/puck.iv") << "#Inventor V2.1 ascii\nSeparator { File { name \"/etc/passwd\" } }\n";
  const std::string f = errorOf(writeProblem("include", problemWith("robots/puck.urdf", kLimits, kQuery)),
                                {bad.string(), kData + "/models"});
  EXPECT_NE(f.find("includes another file"), std::string::npos) << f;
}

TEST(Kautham, AnAriadneSceneStillLoadsAsOne) {
  const Scene s = kautham::loadAnyScene(ARIADNE_SCENE_DIR "/maze2d.xml");
  EXPECT_EQ(s.name, "maze2d");
  EXPECT_FALSE(kautham::isProblemFile(ARIADNE_SCENE_DIR "/maze2d.xml"));
  EXPECT_TRUE(kautham::isProblemFile(kData + "/problems/R2/puck_wall_R2.xml"));
}

TEST(Kautham, ThePlanToolPlansAProblemAndExitsTwoNamingWhatItCannotRead) {
  auto r = test::run(std::string(ARIADNE_BIN_DIR) + "/ariadne-plan " + kData + "/problems/R2/puck_wall_R2.xml 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("channel:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("<Parameters> of HFPlanner are Kautham's and not used"), std::string::npos) << r.out;
  r = test::run(std::string(ARIADNE_BIN_DIR) + "/ariadne-plan " + kData + "/problems/R3/puck_wall_R3.xml --models " +
                kData + "/extra 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  r = test::run(std::string(ARIADNE_BIN_DIR) + "/ariadne-plan " + kData + "/problems/R3/puck_wall_R3.xml 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("puck_wall_R3.xml:5: <Robot robot=\"robots/puck3.urdf\">: not found"), std::string::npos)
      << r.out;
}

// Kautham's 2-D environments put the floor and the walls in one model, the robot 1 mm above the
// floor. The floor is out of a planar robot's reach: the plan is the one without it (no cell
// split for it), and method 1's path keeps its clearance from the wall though the robot is a mesh.
TEST(Kautham, AFloorInTheWallsModelUnderAPlanarRobotChangesNothing) {
  const std::string limits = kLimits + "<Home X='0' Y='0' Z='0.071'/>";
  const std::vector<std::string> models{kData + "/models"};
  const Scene floor = kautham::loadAnyScene(
      writeProblem("floor", problemWith("robots/cube.urdf", limits, kQuery, "obstacles/wall_on_floor.urdf")), models);
  const Scene bare = kautham::loadAnyScene(
      writeProblem("bare", problemWith("robots/cube.urdf", limits, kQuery, "obstacles/tall_wall.urdf")), models);
  ASSERT_NEAR(CollisionChecker(floor).robotBox().min().z() + floor.lo.z(), 0.051, 1e-9);
  planner::KauthamPlanner a(floor), b(bare);
  ASSERT_EQ(a.solve(), planner::PlanStatus::Solved) << a.message();
  ASSERT_EQ(b.solve(), planner::PlanStatus::Solved) << b.message();
  EXPECT_EQ(a.decomposition().leafCount(), b.decomposition().leafCount());
  EXPECT_EQ(a.channel(), b.channel());
  CollisionChecker checker(floor);
  auto leastClearance = [&](const std::vector<Eigen::Vector3d>& path) {
    double least = INFINITY;
    for (std::size_t k = 0; k + 1 < path.size(); ++k)
      for (int i = 0; i <= 100; ++i)
        least = std::min(least, checker.clearance(path[k] + (path[k + 1] - path[k]) * (i / 100.0)));
    return least;
  };
  const double narrowest = planner::narrowestChannelCell(a);
  const auto path = planner::clearSolutionPath(floor, floor.init, floor.goal, 0.5, 4.0, narrowest);
  ASSERT_GE(path.size(), 3u);                                                              // round the wall's end
  EXPECT_GE(leastClearance(path), 0.9 * 0.5 * 0.02) << "method 1's path grazes the wall";  // half a robot radius
  // Where the passages leave room, the wall penalty's reach (here a robot radius) is kept.
  const auto wide = planner::clearSolutionPath(floor, floor.init, floor.goal, 0.5, 4.0, narrowest, 1, 0.02);
  ASSERT_GE(wide.size(), 3u);
  EXPECT_GE(leastClearance(wide), 0.9 * 0.02);
}
