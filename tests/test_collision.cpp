#include <gtest/gtest.h>

#include "ariadne/common/collision.h"
#include "ariadne/common/scene.h"

#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <vector>

using ariadne::CollisionChecker;

namespace {

// A 0.1-wide box obstacle centred at (0.5, 0.5); a sphere robot of radius 0.05.
ariadne::Scene boxScene(int dim = 2) {
  return ariadne::parseScene(
      std::string("<scene name='c' dim='") +
          (dim == 2 ? "2'><bounds min='0 0' max='1 1' z='0'/>" : "3'><bounds min='0 0 0' max='1 1 1'/>") +
          "<robot name='r'><sphere radius='0.05'/></robot>"
          "<obstacle name='b'><box size='0.1 0.1 0.1' xyz='0.5 0.5 0'/></obstacle>" +
          (dim == 2 ? "<query init='0.1 0.1' goal='0.9 0.9'/>" : "<query init='0.1 0.1 0' goal='0.9 0.9 0'/>") +
          "</scene>",
      "c.xml");
}

// A closed box mesh [lo, hi] (12 outward triangles), appended to `m`: several make one model file.
void addBoxMesh(ariadne::Mesh& m, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, bool inward = false) {
  const int o = static_cast<int>(m.vertices.size());
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  for (auto t : std::vector<std::array<int, 3>>{{0, 2, 1},
                                                {1, 2, 3},
                                                {4, 5, 6},
                                                {5, 7, 6},
                                                {0, 1, 4},
                                                {1, 5, 4},
                                                {2, 6, 3},
                                                {3, 6, 7},
                                                {0, 4, 2},
                                                {2, 4, 6},
                                                {1, 3, 5},
                                                {3, 7, 5}})
    m.triangles.push_back({t[0] + o, (inward ? t[2] : t[1]) + o, (inward ? t[1] : t[2]) + o});
}

ariadne::Shape meshShape(std::initializer_list<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes) {
  ariadne::Shape s;
  s.kind = ariadne::Shape::Kind::Mesh;
  for (const auto& [lo, hi] : boxes) addBoxMesh(s.mesh, lo, hi);
  return s;
}

// Kautham's grid demos: a 1 cm cube 1 mm above a floor, the floor and a wall standing in it read
// from one model file.
ariadne::Scene floorScene(int dim) {
  ariadne::Scene s;
  s.dim = dim;
  s.lo = Eigen::Vector3d(0, 0, 0.056);
  s.hi = Eigen::Vector3d(1, 1, dim == 2 ? 0.056 : 1);
  ariadne::Body model;
  model.shapes.push_back(meshShape({{Eigen::Vector3d(0, 0, -0.05), Eigen::Vector3d(1, 1, 0.05)},
                                    {Eigen::Vector3d(0.6, 0, -0.04), Eigen::Vector3d(0.7, 1, 0.06)}}));
  s.obstacles.push_back(model);
  s.robot.shapes.push_back(meshShape({{Eigen::Vector3d::Constant(-0.005), Eigen::Vector3d::Constant(0.005)}}));
  s.init = Eigen::Vector3d(0.1, 0.5, 0.056);
  s.goal = Eigen::Vector3d(0.9, 0.5, 0.056);
  return s;
}

}  // namespace

// A robot that keeps its height never meets the floor it slides over: the floor is not its
// nearest obstacle, and the walls it can reach are. In 3-D the same floor is 1 mm away.
TEST(Collision, APlanarRobotNeverMeetsAFloorItSlidesOverAndSeesTheWallsBeyondIt) {
  CollisionChecker planar(floorScene(2));
  const Eigen::Vector3d q(0.3, 0.5, 0.056);
  EXPECT_NEAR(planar.clearance(q), 0.6 - 0.305, 1e-9);
  EXPECT_EQ(planar.proximity(q, 0.2), CollisionChecker::Proximity::Clear);
  EXPECT_EQ(planar.proximity(q, 0.3), CollisionChecker::Proximity::Near);
  EXPECT_FALSE(planar.inCollision(q));
  EXPECT_TRUE(planar.inCollision(Eigen::Vector3d(0.6, 0.5, 0.056)));
  CollisionChecker spatial(floorScene(3));
  EXPECT_NEAR(spatial.clearance(q), 0.001, 1e-9);
  EXPECT_TRUE(spatial.inCollision(Eigen::Vector3d(0.3, 0.5, 0.05)));
}

// One model file of two solids that overlap: a robot inside both (where a single surface's ray
// parity reads even) collides, as it does inside either alone.
TEST(Collision, ARobotInsideTwoOverlappingSolidsOfOneModelCollides) {
  ariadne::Scene s;
  s.dim = 3;
  s.lo = Eigen::Vector3d::Zero();
  s.hi = Eigen::Vector3d::Ones();
  ariadne::Body model;
  model.shapes.push_back(meshShape({{Eigen::Vector3d::Constant(0.2), Eigen::Vector3d::Constant(0.6)},
                                    {Eigen::Vector3d::Constant(0.4), Eigen::Vector3d::Constant(0.8)}}));
  s.obstacles.push_back(model);
  ariadne::Shape box;
  box.size = Eigen::Vector3d::Constant(0.02);
  s.robot.shapes.push_back(box);
  CollisionChecker c(s);
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d::Constant(0.5)));  // in both
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d::Constant(0.3)));  // in the first only
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d::Constant(0.7)));  // in the second only
  EXPECT_FALSE(c.inCollision(Eigen::Vector3d::Constant(0.9)));
  EXPECT_GT(c.penetrationBound(Eigen::Vector3d::Constant(0.5)), 0.0);
}

// A hollow solid in one model (an outer shell and a cavity's inward-facing one): the cavity is
// free, the wall between the shells is not.
TEST(Collision, TheCavityOfAHollowSolidIsFree) {
  ariadne::Scene s;
  s.dim = 3;
  s.lo = Eigen::Vector3d::Zero();
  s.hi = Eigen::Vector3d::Ones();
  ariadne::Body model;
  model.shapes.push_back(meshShape({}));
  addBoxMesh(model.shapes[0].mesh, Eigen::Vector3d::Constant(0.2), Eigen::Vector3d::Constant(0.8));
  addBoxMesh(model.shapes[0].mesh, Eigen::Vector3d::Constant(0.35), Eigen::Vector3d::Constant(0.65), true);
  s.obstacles.push_back(model);
  ariadne::Shape box;
  box.size = Eigen::Vector3d::Constant(0.02);
  s.robot.shapes.push_back(box);
  CollisionChecker c(s);
  EXPECT_FALSE(c.inCollision(Eigen::Vector3d::Constant(0.5)));  // in the cavity
  EXPECT_TRUE(c.inCollision(Eigen::Vector3d(0.27, 0.5, 0.5)));  // in the wall
  EXPECT_FALSE(c.inCollision(Eigen::Vector3d(0.1, 0.5, 0.5)));  // outside
}

TEST(Collision, ClearanceIsTheDistanceBetweenSurfaces) {
  CollisionChecker c(boxScene());
  // Robot centre 0.2 right of the box face at x = 0.55: surfaces 0.15 apart.
  EXPECT_NEAR(c.clearance({0.75, 0.5, 0}), 0.15, 1e-6);
  EXPECT_FALSE(c.inCollision({0.75, 0.5, 0}));
  EXPECT_TRUE(c.inCollision({0.58, 0.5, 0}));
  EXPECT_EQ(c.clearance({0.58, 0.5, 0}), 0.0);
  EXPECT_GT(c.distanceQueries(), 0u);
}

TEST(Collision, TwoDimensionalScenesIgnoreZ) {
  CollisionChecker c(boxScene());
  EXPECT_TRUE(c.inCollision({0.5, 0.5, 7.0}));
}

TEST(Collision, PenetrationDepthOfSphereInBox) {
  CollisionChecker c(boxScene(3));
  // Sphere centre 0.01 inside the face x = 0.55: it must move 0.06 to be free.
  EXPECT_NEAR(c.penetrationBound({0.54, 0.5, 0}), 0.06, 1e-3);
  EXPECT_NEAR(c.penetration({0.54, 0.5, 0}), 0.06, 1e-3);
  EXPECT_EQ(c.penetrationBound({0.8, 0.5, 0}), 0.0);
}

TEST(Collision, MovingAnObstacleMovesItsCObstacle) {
  CollisionChecker c(boxScene());
  EXPECT_TRUE(c.inCollision({0.5, 0.5, 0}));
  auto box = c.cObstacleBox(0);
  EXPECT_NEAR(box.min().x(), 0.4, 1e-9);
  EXPECT_NEAR(box.max().x(), 0.6, 1e-9);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.3, 0, 0);
  c.setObstaclePose(0, pose);
  EXPECT_FALSE(c.inCollision({0.5, 0.5, 0}));
  EXPECT_TRUE(c.inCollision({0.8, 0.5, 0}));
  EXPECT_NEAR(c.cObstacleBox(0).min().x(), 0.7, 1e-9);
}

TEST(Collision, MeshObstacleIsChecked) {
  ariadne::Scene s = boxScene(3);
  // Replace the box by one triangle in the plane z = 0 covering x, y in [0.4, 0.9].
  s.obstacles[0].shapes[0].kind = ariadne::Shape::Kind::Mesh;
  s.obstacles[0].shapes[0].pose = Eigen::Isometry3d::Identity();
  s.obstacles[0].shapes[0].mesh.vertices = {{0.4, 0.4, 0}, {0.9, 0.4, 0}, {0.4, 0.9, 0}};
  s.obstacles[0].shapes[0].mesh.triangles = {{0, 1, 2}};
  CollisionChecker c(s);
  EXPECT_TRUE(c.inCollision({0.5, 0.5, 0.03}));
  EXPECT_FALSE(c.inCollision({0.5, 0.5, 0.2}));
  EXPECT_NEAR(c.clearance({0.5, 0.5, 0.2}), 0.15, 1e-6);
  // A surface point 0.03 from the sphere's centre stays inside it for any move under 0.02.
  EXPECT_NEAR(c.penetrationBound({0.5, 0.5, 0.03}), 0.02, 1e-9);
  EXPECT_EQ(c.penetrationBound({0.5, 0.5, 0.2}), 0.0);
}

namespace {
// A cube mesh of half-size h about c, outward-facing triangles; `open` leaves out its top (+z).
ariadne::Mesh cubeMesh(const Eigen::Vector3d& c, double h, bool open = false) {
  ariadne::Mesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.push_back(c + h * Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1));
  const std::array<std::array<int, 4>, 6> faces{{{0, 2, 3, 1},
                                                 {4, 5, 7, 6},
                                                 {0, 1, 5, 4},  // -z, +z, -y
                                                 {2, 6, 7, 3},
                                                 {0, 4, 6, 2},
                                                 {1, 3, 7, 5}}};  // +y, -x, +x
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (open && f == 1) continue;
    const auto& q = faces[f];
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

ariadne::Scene meshScene(const ariadne::Mesh& mesh, const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
  ariadne::Scene s = boxScene(3);
  auto& shape = s.obstacles[0].shapes[0];
  shape.kind = ariadne::Shape::Kind::Mesh;
  shape.pose = pose;
  shape.mesh = mesh;
  return s;
}
}  // namespace

TEST(Collision, InsideAClosedMeshThePenetrationBoundIsTheDepthPlusTheRadius) {
  const Eigen::Vector3d c(0.5, 0.5, 0.5);
  EXPECT_TRUE(ariadne::meshIsClosed(cubeMesh(c, 0.1)));
  CollisionChecker k(meshScene(cubeMesh(c, 0.1)));
  EXPECT_NEAR(k.penetrationBound(c), 0.1 + 0.05, 1e-9);                  // the centre: 0.1 deep
  EXPECT_NEAR(k.penetrationBound({0.5, 0.5, 0.57}), 0.03 + 0.05, 1e-9);  // 0.03 below the top
  EXPECT_NEAR(k.penetrationBound({0.5, 0.5, 0.63}), 0.05 - 0.03, 1e-9);  // 0.03 above it
  EXPECT_EQ(k.penetrationBound({0.5, 0.5, 0.7}), 0.0);                   // clear
  // Open (no top): no inside, only the surface's bound.
  EXPECT_FALSE(ariadne::meshIsClosed(cubeMesh(c, 0.1, true)));
  CollisionChecker o(meshScene(cubeMesh(c, 0.1, true)));
  EXPECT_EQ(o.penetrationBound(c), 0.0);
  EXPECT_NEAR(o.penetrationBound({0.5, 0.5, 0.43}), 0.05 - 0.03, 1e-9);  // 0.03 above the bottom
}

// Seeded random points against a turned cube: the bound says "inside" (more than the radius)
// exactly where the point is inside the solid, as the box's own geometry says.
TEST(Collision, ClosedMeshInsideTestAgreesWithTheSolidsGeometry) {
  const Eigen::Vector3d c(0.5, 0.5, 0.5);
  const double h = 0.12;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translate(c).rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized())).translate(-c);
  CollisionChecker k(meshScene(cubeMesh(c, h), pose));
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> u(0.25, 0.75);
  int inside = 0;
  for (int n = 0; n < 3000; ++n) {
    const double z = u(rng), y = u(rng), x = u(rng);  // last coordinate first: test_support.h, draw order
    const Eigen::Vector3d q(x, y, z);
    const Eigen::Vector3d local = pose.inverse() * q - c;
    const double depth = h - local.cwiseAbs().maxCoeff();  // > 0 inside, its distance to the surface
    if (std::fabs(depth) < 1e-6) continue;
    const double bound = k.penetrationBound(q);
    if (depth > 0) {
      ++inside;
      EXPECT_NEAR(bound, 0.05 + depth, 1e-9) << "seed 20261217, point " << n << " at " << q.transpose();
    } else {
      EXPECT_LE(bound, 0.05) << "seed 20261217, point " << n << " at " << q.transpose();
    }
  }
  EXPECT_GT(inside, 100);
}

TEST(Collision, AnOpenMeshIsAcceptedWithAWarningThatNamesItsFileAndLine) {
  const auto dir = std::filesystem::temp_directory_path() / ("ariadne-open-mesh-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "open.stl") << "solid open\nfacet normal 0 0 1\nouter loop\nvertex 0.4 0.4 0.5\n"
                                     "vertex 0.6 0.4 0.5\nvertex 0.4 0.6 0.5\nendloop\nendfacet\nendsolid open\n";
  std::ofstream(dir / "s.xml") << "<scene name='o' dim='3'>\n<bounds min='0 0 0' max='1 1 1'/>\n"
                                  "<robot name='r'><sphere radius='0.05'/></robot>\n"
                                  "<obstacle name='m'>\n<mesh file='open.stl'/>\n</obstacle>\n"
                                  "<query init='0.1 0.1 0.1' goal='0.9 0.9 0.9'/>\n</scene>\n";
  const ariadne::Scene s = ariadne::loadScene((dir / "s.xml").string());
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find((dir / "s.xml").string() + ":5: <mesh file=\"open.stl\">: the mesh is open"),
            std::string::npos)
      << s.warnings[0];
  EXPECT_TRUE(ariadne::loadScene(std::string(ARIADNE_SCENE_DIR) + "/hole3d.xml").warnings.empty());
  std::filesystem::remove_all(dir);
}

TEST(Collision, NoObstacles) {
  ariadne::Scene s = boxScene();
  s.obstacles.clear();
  CollisionChecker c(s);
  EXPECT_FALSE(c.inCollision({0.5, 0.5, 0}));
  EXPECT_TRUE(std::isinf(c.clearance({0.5, 0.5, 0})));
}

// The threshold query against the distance query, over seeded random configurations, for every
// robot primitive (including unrotated boxes, whose bounding boxes decide without FCL's narrow
// phase, and a rotated box, which does not).
TEST(Collision, ProximityAgreesWithClearance) {
  const char* robots[] = {"<box size='0.06 0.06 0.06'/>", "<box size='0.06 0.04 0.06' rpy='0 0 0.4'/>",
                          "<sphere radius='0.03'/>", "<cylinder radius='0.03' length='0.05'/>"};
  for (int dim : {2, 3}) {
    for (const char* robot : robots) {
      const std::string xml =
          std::string("<scene name='p' dim='") +
          (dim == 2 ? "2'><bounds min='0 0' max='1 1' z='0'/>" : "3'><bounds min='0 0 0' max='1 1 1'/>") +
          "<robot name='r'>" + robot +
          "</robot>"
          "<obstacle name='a'><box size='0.3 0.1 0.2' xyz='0.4 0.5 0'/></obstacle>"
          "<obstacle name='b'><box size='0.2 0.2 0.2' xyz='0.75 0.25 0' rpy='0 0 0.5'/></obstacle>"
          "<obstacle name='c'><sphere radius='0.1' xyz='0.2 0.2 0'/></obstacle>" +
          (dim == 2 ? "<query init='0.9 0.9' goal='0.95 0.95'/>" : "<query init='.9 .9 .9' goal='.95 .95 .95'/>") +
          "</scene>";
      CollisionChecker c(ariadne::parseScene(xml, "p.xml"));
      std::mt19937 rng(11);
      std::uniform_real_distribution<double> u(0, 1), ur(0.001, 0.1);
      for (int i = 0; i < 3000; ++i) {
        const double z = dim == 3 ? u(rng) * 0.2 - 0.1 : 0.0, y = u(rng), x = u(rng);  // last first: draw order
        const Eigen::Vector3d q(x, y, z);
        const double r = ur(rng);
        const double d = c.clearance(q);
        const auto p = c.proximity(q, r);
        const bool hit = c.inCollision(q);
        SCOPED_TRACE(::testing::Message() << "robot " << robot << " dim " << dim << " q " << q.transpose() << " r " << r
                                          << " clearance " << d);
        EXPECT_EQ(hit, d == 0.0);
        EXPECT_EQ(p == CollisionChecker::Proximity::Colliding, hit);
        if (p == CollisionChecker::Proximity::Clear) {
          EXPECT_GE(d, r - 1e-9);
        }
        if (d >= r * 1.5 + 0.05) {  // grown boxes are a superset
          EXPECT_EQ(p, CollisionChecker::Proximity::Clear);
        }
      }
    }
  }
}

// nearParts lists each (robot part, obstacle part) pair within the cap, nearest first, the first
// one's distance the clearance, each direction the way its own distance grows (central
// differences of a scene holding that obstacle alone), pairs that overlap (where q collides, the
// others are still listed) and pairs beyond the cap left out, and at most `max` of them. Seeded; a failure prints the
// robot and the point.
TEST(Collision, NearPartsAreEachPairsDistanceAndTheWayItGrows) {
  const char* robots[] = {"<box size='0.06 0.06 0.06'/>", "<sphere radius='0.03'/>",
                          "<box size='0.06 0.04 0.06'/><sphere radius='0.02' xyz='0.05 0 0'/>"};
  const char* obstacles[] = {"<box size='0.3 0.1 0.2' xyz='0.4 0.5 0.5'/>",
                             "<box size='0.2 0.2 0.2' xyz='0.7 0.3 0.5' rpy='0 0 0.5'/>",
                             "<sphere radius='0.1' xyz='0.3 0.25 0.5'/>"};
  for (const char* robot : robots) {
    auto sceneOf = [&](int only) {
      std::string xml = std::string("<scene name='p' dim='3'><bounds min='0 0 0' max='1 1 1'/><robot>") + robot +
                        "</robot>";
      for (int k = 0; k < 3; ++k)
        if (only < 0 || only == k) xml += std::string("<obstacle>") + obstacles[k] + "</obstacle>";
      return ariadne::parseScene(xml + "<query init='.9 .9 .9' goal='.95 .95 .95'/></scene>", "p.xml");
    };
    CollisionChecker all(sceneOf(-1));
    std::vector<std::unique_ptr<CollisionChecker>> alone;
    for (int k = 0; k < 3; ++k) alone.push_back(std::make_unique<CollisionChecker>(sceneOf(k)));
    const std::size_t robot_parts = std::string(robot).find("<sphere radius='0.02'") != std::string::npos ? 2 : 1;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.1, 0.9), uz(0.3, 0.7);
    const double cap = 0.08;
    int listed = 0;
    for (int i = 0; i < 400; ++i) {
      const double z = uz(rng), y = u(rng), x = u(rng);  // last first: draw order
      const Eigen::Vector3d q(x, y, z);
      SCOPED_TRACE(::testing::Message() << "robot " << robot << " q " << q.transpose());
      CollisionChecker::PartDistance near[8];
      const std::size_t n = all.nearParts(q, cap, near, 8);
      const double clearance = all.clearance(q);
      if (clearance > 0 && clearance < cap) {
        ASSERT_GT(n, 0u);
        EXPECT_NEAR(near[0].distance, clearance, 1e-6);
      }
      if (clearance >= cap) EXPECT_EQ(n, 0u);
      for (std::size_t j = 0; j < n; ++j) {
        ++listed;
        const auto& p = near[j];
        if (j > 0) EXPECT_GE(p.distance, near[j - 1].distance);
        EXPECT_GT(p.distance, 0.0);
        EXPECT_LT(p.distance, cap);
        EXPECT_TRUE(p.convex);
        EXPECT_NEAR(p.away.norm(), 1.0, 1e-9);
        const std::size_t obstacle = p.pair % 3;
        ASSERT_LT(p.pair / 3, robot_parts);
        if (robot_parts == 1) {  // then the pair's distance is its obstacle's clearance
          CollisionChecker& c = *alone[obstacle];
          EXPECT_NEAR(c.clearance(q), p.distance, 1e-6);
          const double h = 1e-5;
          Eigen::Vector3d g;
          for (int a = 0; a < 3; ++a) {
            const Eigen::Vector3d e = Eigen::Vector3d::Unit(a) * h;
            g[a] = (c.clearance(q + e) - c.clearance(q - e)) / (2 * h);
          }
          EXPECT_GT(g.normalized().dot(p.away), 0.999)
              << "numeric " << g.transpose() << " listed " << p.away.transpose();
        }
      }
      CollisionChecker::PartDistance one[1];
      EXPECT_EQ(all.nearParts(q, cap, one, 1), std::min<std::size_t>(n, 1));
      if (n > 0) EXPECT_EQ(one[0].pair, near[0].pair);
    }
    EXPECT_GT(listed, 100) << robot;
  }
}

// The closed-form tests (sphere, box and upright cylinder robots against rotated boxes and
// spheres) answer as FCL's distance does: seeded random configurations, each judged collision
// free exactly when its clearance is positive, except within a hair of touching. A failure
// prints the shapes, the seed and the configuration. (A cylinder against a tilted box has no
// closed form and goes to GJK.)
TEST(Collision, ClosedFormOverlapAgreesWithFclDistance) {
  const char* robots[] = {"<sphere radius='0.03'/>", "<box size='0.06 0.04 0.05'/>",
                          "<cylinder radius='0.03' length='0.05'/>", "<box size='0.06 0.04 0.05' rpy='0 0 0.4'/>"};
  const char* obstacles[] = {"<box size='0.2 0.1 0.1' xyz='0.5 0.5 0' rpy='0 0 0.7'/>",
                             "<box size='0.2 0.1 0.1' xyz='0.5 0.5 0.02' rpy='0.3 0.2 0.7'/>",
                             "<sphere radius='0.08' xyz='0.5 0.5 0'/>"};
  for (int dim : {2, 3})
    for (const char* robot : robots)
      for (const char* obstacle : obstacles) {
        const std::string bounds = dim == 2 ? "<bounds min='0 0' max='1 1' z='0'/>"
                                            : "<bounds min='0 0 -0.5' max='1 1 0.5'/>";
        const std::string query = dim == 2 ? "<query init='0.1 0.1' goal='0.9 0.9'/>"
                                           : "<query init='0.1 0.1 0' goal='0.9 0.9 0'/>";
        const ariadne::Scene s = ariadne::parseScene("<scene name='p' dim='" + std::to_string(dim) + "'>" + bounds +
                                                         "<robot name='r'>" + robot + "</robot><obstacle name='o'>" +
                                                         obstacle + "</obstacle>" + query + "</scene>",
                                                     "closed_form.xml");
        ariadne::CollisionChecker checker(s);
        std::mt19937_64 rng(11);
        std::uniform_real_distribution<double> u(0.3, 0.7), w(-0.12, 0.12);
        int hits = 0;
        for (int k = 0; k < 3000; ++k) {
          const double z = dim == 3 ? w(rng) : 0.0, y = u(rng), x = u(rng);  // last first: draw order
          const Eigen::Vector3d q(x, y, z);
          const double c = checker.clearance(q);
          if (c > 0 && c < 1e-7) continue;  // touching, within FCL's own tolerance
          const bool hit = checker.inCollision(q);
          hits += hit;
          EXPECT_EQ(hit, c <= 0) << robot << " vs " << obstacle << " dim " << dim << " seed 11 sample " << k << " at "
                                 << q.transpose() << ", clearance " << c;
          if (hit != (c <= 0)) return;
        }
        EXPECT_GT(hits, 100) << robot << " vs " << obstacle;
      }
}

// The pairs without a closed form go to GJK (and a mesh's triangles under their tree): tilted
// cylinders, cylinder obstacles, a triangle mesh, against every robot shape. Seeded random
// configurations, each judged as FCL's distance judges it, except within a micrometre of touching.
TEST(Collision, GjkOverlapAgreesWithFclDistanceForEveryOtherPair) {
  const char* robots[] = {"<sphere radius='0.03'/>", "<box size='0.06 0.04 0.05' rpy='0.2 0.1 0.4'/>",
                          "<cylinder radius='0.03' length='0.05'/>",
                          "<cylinder radius='0.03' length='0.05' rpy='0.5 0.3 0'/>"};
  const std::string mesh = std::string(ARIADNE_SCENE_DIR) + "/plate_with_hole.stl";
  const std::string obstacles[] = {"<box size='0.2 0.1 0.1' xyz='0.5 0.5 0.02' rpy='0.3 0.2 0.7'/>",
                                   "<cylinder radius='0.08' length='0.1' xyz='0.5 0.5 0'/>",
                                   "<cylinder radius='0.08' length='0.1' xyz='0.5 0.5 0' rpy='0.6 0.2 0.1'/>",
                                   "<mesh file='" + mesh + "' scale='0.5' xyz='0.5 0.5 0' rpy='0.1 0.2 0'/>"};
  for (const char* robot : robots)
    for (const std::string& obstacle : obstacles) {
      const ariadne::Scene s = ariadne::parseScene(
          std::string("<scene name='p' dim='3'><bounds min='0 0 -0.5' max='1 1 0.5'/><robot name='r'>") + robot +
              "</robot><obstacle name='o'>" + obstacle +
              "</obstacle><query init='0.1 0.1 0' goal='0.9 0.9 0'/></scene>",
          "gjk.xml");
      ariadne::CollisionChecker checker(s);
      std::mt19937_64 rng(13);
      std::uniform_real_distribution<double> u(0.2, 0.8), w(-0.12, 0.12);
      int hits = 0, misses = 0;
      for (int k = 0; k < 3000; ++k) {
        if (k == 1500) {  // the second half with the obstacle moved and turned (a mesh's tree refitted)
          Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
          pose.translation() = Eigen::Vector3d(0.05, -0.04, 0.02);
          pose.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
          checker.setObstaclePose(0, pose * s.obstacles[0].pose);
        }
        const double z = w(rng), y = u(rng), x = u(rng);  // last coordinate first: draw order
        const Eigen::Vector3d q(x, y, z);
        const double c = checker.clearance(q);
        if (c > 0 && c < 1e-6) continue;  // touching, within FCL's own tolerance
        const bool hit = checker.inCollision(q);
        hits += hit;
        misses += !hit;
        EXPECT_EQ(hit, c <= 0) << robot << " vs " << obstacle << " seed 13 sample " << k << " at " << q.transpose()
                               << ", clearance " << c;
        if (hit != (c <= 0)) break;
      }
      EXPECT_GT(hits, 100) << robot << " vs " << obstacle;
      EXPECT_GT(misses, 100) << robot << " vs " << obstacle;
    }
}

// A robot wholly inside a thick closed mesh obstacle (a wall read from a model file) meets none of
// its surfaces, yet collides; the same robot beside it does not, and a mesh robot likewise.
TEST(Collision, ARobotWhollyInsideAClosedMeshCollides) {
  auto cube = [](double lo, double hi) {
    return meshShape({{Eigen::Vector3d::Constant(lo), Eigen::Vector3d::Constant(hi)}});
  };
  ariadne::Scene s;
  s.dim = 3;
  s.lo = Eigen::Vector3d::Zero();
  s.hi = Eigen::Vector3d::Ones();
  ariadne::Body wall;
  wall.shapes.push_back(cube(0.3, 0.7));
  ASSERT_TRUE(ariadne::meshIsClosed(wall.shapes[0].mesh));
  s.obstacles.push_back(wall);
  ariadne::Shape box;
  box.size = Eigen::Vector3d::Constant(0.05);
  s.robot.shapes.push_back(box);
  CollisionChecker primitive(s);
  EXPECT_TRUE(primitive.inCollision(Eigen::Vector3d(0.5, 0.5, 0.5)));
  EXPECT_FALSE(primitive.inCollision(Eigen::Vector3d(0.15, 0.5, 0.5)));
  s.robot.shapes[0] = cube(-0.025, 0.025);
  CollisionChecker mesh(s);
  EXPECT_TRUE(mesh.inCollision(Eigen::Vector3d(0.5, 0.5, 0.5)));
  EXPECT_FALSE(mesh.inCollision(Eigen::Vector3d(0.15, 0.5, 0.5)));
}
