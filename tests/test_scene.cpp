#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>

#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"
#include "ariadne/common/scene.h"
#include "test_support.h"

using ariadne::InputError;
using ariadne::parseScene;

namespace {

std::string scene(const std::string& body, const std::string& attrs = "name='t' dim='2'") {
  return "<scene " + attrs + ">\n" + body + "</scene>\n";
}
const std::string kBounds = " <bounds min='0 0' max='1 1' z='0'/>\n";
const std::string kRobot = " <robot name='r'><sphere radius='0.05'/></robot>\n";
const std::string kQuery = " <query init='0.1 0.1' goal='0.9 0.9'/>\n";

// Parses and returns the error; fails the test if parsing succeeds.
InputError errorOf(const std::string& xml, const std::string& origin = "t.xml") {
  try {
    parseScene(xml, origin);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError for:\n" << xml;
  return InputError("", 0, "");
}

}  // namespace

TEST(Scene, ParsesEveryShapeAndPose) {
  const std::string obj = ariadne::test::writeFile("scene/tri.obj",
                                                   "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n");
  auto s = parseScene(
      scene(kBounds +
            " <robot name='r'><box size='0.1 0.1 0.1'/><sphere radius='0.02' xyz='0.05 0 0'/></robot>\n"
            " <obstacle name='a' xyz='0.5 0.5 0'><cylinder radius='0.1' length='0.2' rpy='0 0 1.5'/></obstacle>\n"
            " <obstacle name='b'><mesh file='tri.obj' scale='0.5'/></obstacle>\n" +
            kQuery + " <planner max-depth='6' min-depth='1' samples-per-cell='8' hf-method='sor'/>\n"),
      (ariadne::test::tempDir() / "scene" / "s.xml").string());
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.dim, 2);
  ASSERT_EQ(s.robot.shapes.size(), 2u);
  EXPECT_EQ(s.robot.shapes[1].pose.translation().x(), 0.05);
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_DOUBLE_EQ(s.obstacles[0].pose.translation().x(), 0.5);
  EXPECT_EQ(s.obstacles[1].shapes[0].mesh.triangles.size(), 2u);
  EXPECT_DOUBLE_EQ(s.obstacles[1].shapes[0].mesh.vertices[1].x(), 0.5);  // scaled
  EXPECT_EQ(s.planner.max_depth, 6);
  EXPECT_EQ(s.planner.samples_per_cell, 8);
  EXPECT_EQ(s.planner.hf_method, "sor");
  EXPECT_EQ(s.query_line, 6);
}

TEST(Scene, DefaultsWhenPlannerIsAbsent) {
  auto s = parseScene(scene(kBounds + kRobot + kQuery), "t.xml");
  EXPECT_EQ(s.planner.max_depth, 8);
  EXPECT_EQ(s.planner.hf_method, "ldlt");
  EXPECT_TRUE(s.obstacles.empty());
}

TEST(Scene, MalformedXmlNamesTheLine) {
  auto e = errorOf("<scene name='t' dim='2'>\n <bounds min='0 0' max='1 1'>\n</scene>\n");
  EXPECT_GE(e.line(), 2);  // tinyxml2 names the line of the unclosed element
  EXPECT_NE(e.message().find("malformed XML"), std::string::npos) << e.what();
}

TEST(Scene, MissingRobot) {
  auto e = errorOf(scene(kBounds + kQuery));
  EXPECT_NE(e.message().find("no <robot>"), std::string::npos) << e.what();
}

TEST(Scene, UnknownShapeNamesTheLine) {
  auto e = errorOf(scene(kBounds + kRobot + " <obstacle name='x'><cone radius='1'/></obstacle>\n" + kQuery));
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(e.message().find("unknown shape <cone>"), std::string::npos) << e.what();
}

TEST(Scene, NonNumberNamesAttribute) {
  auto e = errorOf(scene(kBounds + " <robot name='r'><sphere radius='abc'/></robot>\n" + kQuery));
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(e.message().find("'radius'"), std::string::npos) << e.what();
  EXPECT_NE(e.message().find("not a finite number"), std::string::npos) << e.what();
  auto nan = errorOf(scene(kBounds + " <robot name='r'><sphere radius='nan'/></robot>\n" + kQuery));
  EXPECT_NE(nan.message().find("not a finite number"), std::string::npos) << nan.what();
}

TEST(Scene, WrongCountOfNumbers) {
  auto e = errorOf(scene(" <bounds min='0 0 0' max='1 1' z='0'/>\n" + kRobot + kQuery));
  EXPECT_NE(e.message().find("expected 2 numbers, got 3"), std::string::npos) << e.what();
}

TEST(Scene, MissingMeshFile) {
  auto e = errorOf(scene(kBounds + kRobot + " <obstacle name='m'><mesh file='nowhere.stl'/></obstacle>\n" + kQuery),
                   "/tmp/does-not-matter/s.xml");
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(e.message().find("cannot open mesh file"), std::string::npos) << e.what();
  EXPECT_NE(e.message().find("nowhere.stl"), std::string::npos) << e.what();
}

TEST(Scene, InitOrGoalOutsideBounds) {
  auto e = errorOf(scene(kBounds + kRobot + " <query init='1.5 0.1' goal='0.9 0.9'/>\n"));
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(e.message().find("'init' lies outside"), std::string::npos) << e.what();
  auto g = errorOf(scene(kBounds + kRobot + " <query init='0.1 0.1' goal='0.9 -0.1'/>\n"));
  EXPECT_NE(g.message().find("'goal' lies outside"), std::string::npos) << g.what();
}

TEST(Scene, UnknownDim) {
  auto e = errorOf(scene(kBounds + kRobot + kQuery, "name='t' dim='4'"));
  EXPECT_NE(e.message().find("unknown dim '4'"), std::string::npos) << e.what();
}

TEST(Scene, MaxDepthThatWouldNotFit) {
  auto e = errorOf(scene(kBounds + kRobot + kQuery + " <planner max-depth='40'/>\n"));
  EXPECT_NE(e.message().find("would not fit in memory"), std::string::npos) << e.what();
  auto e3 = errorOf(scene(" <bounds min='0 0 0' max='1 1 1'/>\n" + kRobot +
                              " <query init='.1 .1 .1' goal='.9 .9 .9'/>\n" + " <planner max-depth='9'/>\n",
                          "name='t' dim='3'"));
  EXPECT_NE(e3.message().find("at most 8"), std::string::npos) << e3.what();
}

TEST(Scene, RefinementIsAlongTheChannelIn3DAndFullIn2DUnlessAsked) {
  const auto plain = parseScene(scene(kBounds + kRobot + kQuery), "t.xml");
  EXPECT_EQ(plain.planner.refine, ariadne::Refinement::Auto);
  EXPECT_FALSE(refinesAlongChannel(plain));
  auto three = plain;
  three.dim = 3;
  EXPECT_TRUE(refinesAlongChannel(three));
  three.planner.refine = ariadne::Refinement::Full;
  EXPECT_FALSE(refinesAlongChannel(three));
  EXPECT_EQ(parseScene(scene(kBounds + kRobot + kQuery + " <planner refine='auto'/>\n"), "t.xml").planner.refine,
            ariadne::Refinement::Auto);
  EXPECT_EQ(parseScene(scene(kBounds + kRobot + kQuery + " <planner refine='full'/>\n"), "t.xml").planner.refine,
            ariadne::Refinement::Full);
  const auto s = parseScene(scene(kBounds + kRobot + kQuery + " <planner refine='channel' coarse-depth='4'/>\n"),
                            "t.xml");
  EXPECT_EQ(s.planner.refine, ariadne::Refinement::Channel);
  EXPECT_EQ(s.planner.coarse_depth, 4);
  auto e = errorOf(scene(kBounds + kRobot + kQuery + " <planner refine='lazy'/>\n"));
  EXPECT_NE(e.message().find("'refine': unknown 'lazy' (expected full, channel or auto)"), std::string::npos)
      << e.what();
  EXPECT_EQ(e.line(), 5) << e.what();
  e = errorOf(scene(kBounds + kRobot + kQuery + " <planner max-depth='6' coarse-depth='7'/>\n"));
  EXPECT_NE(e.message().find("'coarse-depth': expected a whole number in [1, 6]"), std::string::npos) << e.what();
  e = errorOf(scene(kBounds + kRobot + kQuery + " <planner refine-levels='0'/>\n"));
  EXPECT_NE(e.message().find("'refine-levels'"), std::string::npos) << e.what();
}

TEST(Scene, UnknownAttributeIsAnError) {
  auto e = errorOf(scene(kBounds + kRobot + kQuery + " <planner max-detph='6'/>\n"));
  EXPECT_NE(e.message().find("unknown attribute 'max-detph'"), std::string::npos) << e.what();
}

TEST(Scene, EmptyBodyAndBadBounds) {
  auto e = errorOf(scene(kBounds + " <robot name='r'></robot>\n" + kQuery));
  EXPECT_NE(e.message().find("at least one shape"), std::string::npos) << e.what();
  auto b = errorOf(scene(" <bounds min='0 0' max='0 1'/>\n" + kRobot + kQuery));
  EXPECT_NE(b.message().find("max must exceed min"), std::string::npos) << b.what();
}

TEST(Mesh, AsciiAndBinaryStlAgree) {
  const std::string ascii = ariadne::test::writeFile(
      "mesh/a.stl",
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n");
  std::string bin(84 + 50, '\0');
  std::uint32_t one = 1;
  std::memcpy(&bin[80], &one, 4);
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::memcpy(&bin[84 + 12], v, sizeof v);
  const std::string binary = ariadne::test::writeFile("mesh/b.stl", bin);
  auto a = ariadne::loadMesh(ascii, 2.0), b = ariadne::loadMesh(binary, 2.0);
  ASSERT_EQ(a.triangles.size(), 1u);
  ASSERT_EQ(b.triangles.size(), 1u);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(a.vertices[k].isApprox(b.vertices[k])) << k;
  EXPECT_DOUBLE_EQ(a.vertices[1].x(), 2.0);
}

TEST(Mesh, BadFilesNameTheProblem) {
  const std::string truncated = ariadne::test::writeFile("mesh/t.stl", std::string(84, '\0') + "xx");
  std::string bin(84, '\0');
  std::uint32_t many = 5;
  std::memcpy(&bin[80], &many, 4);
  const std::string shortBin = ariadne::test::writeFile("mesh/s.stl", bin);
  EXPECT_THROW(ariadne::loadMesh(shortBin, 1), InputError);
  const std::string badObj = ariadne::test::writeFile("mesh/bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
  try {
    ariadne::loadMesh(badObj, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(e.message().find("refers to no vertex"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ariadne::loadMesh(ariadne::test::writeFile("mesh/x.ply", "ply"), 1), InputError);
  (void)truncated;
}

// --- input files: regular files within their kind's limit, read no further than it ---

namespace {
std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}
}  // namespace

TEST(InputFile, ADeviceAsMeshIsRefusedAtOnceNamingSceneAndMesh) {
  const std::string path = ariadne::test::writeFile(
      "input/dev.xml", scene(kBounds + kRobot + " <obstacle name='m'><mesh file='/dev/zero'/></obstacle>\n" + kQuery));
  const auto t0 = std::chrono::steady_clock::now();
  const std::string m = messageOf([&] { ariadne::loadScene(path); });
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));  // it once read 2.1 GB
  EXPECT_NE(m.find(path + ":4: <mesh file=\"/dev/zero\">: /dev/zero: not a regular file (a character device)"),
            std::string::npos)
      << m;
  const std::string fifo = (ariadne::test::tempDir() / "input" / "mesh.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string f = messageOf([&] { ariadne::loadMesh(fifo, 1); });  // no writer: must not block
  EXPECT_NE(f.find(fifo + ": not a regular file (a FIFO)"), std::string::npos) << f;
}

TEST(InputFile, ADirectoryAsSceneOrMeshIsNotARegularFile) {
  const std::string dir = (ariadne::test::tempDir() / "input" / "a_dir.stl").string();
  std::filesystem::create_directories(dir);
  for (const std::string& m :
       {messageOf([&] { ariadne::loadScene(dir); }), messageOf([&] { ariadne::loadMesh(dir, 1); })})
    EXPECT_EQ(m, dir + ": not a regular file (a directory)");
  EXPECT_NE(messageOf([] { ariadne::loadScene("/nonexistent/s.xml"); }).find("cannot open scene file"),
            std::string::npos);
}

TEST(InputFile, FilesOverTheirLimitAreRefusedBeforeReading) {
  // Sparse: the size is there, the blocks are not; reading them would take seconds and memory.
  const std::string big = ariadne::test::writeFile("input/big.xml", "<scene/>");
  std::filesystem::resize_file(big, ariadne::kMaxSceneBytes + 1);
  EXPECT_EQ(messageOf([&] { ariadne::loadScene(big); }),
            big + ": is 16777217 bytes, the limit for scene files is 16777216 bytes (16 MiB)");
  const std::string mesh = ariadne::test::writeFile("input/big.stl", "solid x\n");
  std::filesystem::resize_file(mesh, ariadne::kMaxMeshBytes + 1);
  EXPECT_NE(
      messageOf([&] { ariadne::loadMesh(mesh, 1); }).find("the limit for mesh files is 268435456 bytes (256 MiB)"),
      std::string::npos);
  const std::string ok = ariadne::test::writeFile("input/ok.txt", "0123456789");
  EXPECT_EQ(ariadne::readInputFile(ok, 10, "test"), "0123456789");
  EXPECT_EQ(ariadne::checkInputFile(ok, 10, "test").size, 10u);
  EXPECT_EQ(ariadne::checkInputFile(ok, 10, "test").permissions, 0600u);
  EXPECT_NE(
      messageOf([&] { ariadne::readInputFile(ok, 9, "test"); }).find("is 10 bytes, the limit for test files is 9"),
      std::string::npos);
}

TEST(InputFile, AFileThatGrowsWhileReadStopsAtTheLimit) {
  const std::string path = ariadne::test::writeFile("input/grows.txt", std::string(50, 'a'));
  std::size_t got = 0;
  const std::string m = messageOf([&] {
    ariadne::streamInputFile(
        path, 100, "test",
        [&](const char*, std::size_t n) {
          if (got == 0) std::ofstream(path, std::ios::app) << std::string(1000, 'b');
          got += n;
        },
        16);
  });
  EXPECT_EQ(m, path + ": grew past the limit for test files (100 bytes) while being read");
  EXPECT_LE(got, 100u);
}
