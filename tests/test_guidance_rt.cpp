// The real-time promises of the guidance library on planned scenes: no heap allocation over many
// thousands of ticks of each method, and a probe moved along the way feels forces that point
// along it and stay within the device's limits.
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "ariadne/guidance/clearance.h"

#include "ariadne/guidance/primitives.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/guidance/safety.h"
#include "guidance_fixture.h"

#include "alloc_counter.h"  // replaces operator new for this binary

using namespace ariadne;
using namespace ariadne::guidance;

namespace {

const std::string kScenes = ARIADNE_SCENE_DIR;

struct Probe {
  std::vector<Eigen::Vector3d> way;
};

}  // namespace

class GuidedShippedScene : public ::testing::TestWithParam<const char*> {};

TEST_P(GuidedShippedScene, NoHeapAllocationInTicks) {
  test::GuidedScene s(kScenes + "/" + GetParam());
  DeviceCapabilities caps;
  ForceFilter filter;
  filter.configure(caps, 0.2);
  const auto way = test::resample(s.centres, 0.0005);
  GuidanceMethod* methods[] = {&s.path, &s.balls, &s.channels};
  for (GuidanceMethod* m : methods) {
    m->reset();
    filter.engage();
    g_allocations = 0;
    g_counting = true;
    Eigen::Vector3d prev = way.front();
    double sum = 0;
    for (int pass = 0; pass < 3; ++pass)
      for (const auto& q : way) {
        const auto t = m->tick(q, (q - prev) * 1000.0);
        sum += filter.apply(t.force, 1e-3).x();
        prev = q;
      }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << m->name() << " allocated on " << GetParam();
    EXPECT_GT(way.size() * 3, 5000u);
    EXPECT_TRUE(std::isfinite(sum));
  }
  // Through the renderer with a clearance field, which it hands to the method before each tick
  // (the balls move their centres off the walls with it).
  CollisionChecker checker(s.scene);
  const ClearanceField field = guidanceClearance(checker);
  GuidanceRenderer renderer;
  renderer.configure(caps, s.gains);
  renderer.setClearance(&field);
  for (GuidanceMethod* m : methods) {
    m->reset();
    renderer.select(m);
    g_allocations = 0;
    g_counting = true;
    Eigen::Vector3d prev = way.front();
    double sum = 0;
    for (const auto& q : way) {
      sum += renderer.render(q, (q - prev) * 1000.0, 1e-3).x();
      prev = q;
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << m->name() << " allocated through the renderer on " << GetParam();
    EXPECT_TRUE(std::isfinite(sum));
  }
}

// The probe follows what each method guides along (the PRM path, the channel's cell centres) at
// 5 cm/s with 1 kHz ticks; the force must pull along the way on most ticks (it also pulls
// sideways onto the path, and at the goal it pulls to the vertex) and never exceed the device.
TEST_P(GuidedShippedScene, ProbeAlongTheWayFeelsForcesAlongItWithinLimits) {
  test::GuidedScene s(kScenes + "/" + GetParam());
  DeviceCapabilities caps;
  ForceFilter filter;
  filter.configure(caps, 0.0);
  struct Case {
    GuidanceMethod* method;
    std::vector<Eigen::Vector3d> way;
  } cases[] = {{&s.path, test::resample(s.prm_path, 0.00005)}, {&s.balls, test::resample(s.centres, 0.00005)}};
  for (auto& c : cases) {
    c.method->reset();
    int along = 0, counted = 0, atGoal = 0;
    double peak = 0;
    for (std::size_t i = 0; i + 1 < c.way.size(); ++i) {
      const Eigen::Vector3d& q = c.way[i];
      const Eigen::Vector3d dir = (c.way[i + 1] - q).normalized();
      const auto t = c.method->tick(q, dir * 0.05);
      const Eigen::Vector3d f = filter.apply(t.force, 1e-3);
      peak = std::max(peak, f.norm());
      if (t.state == GuidanceState::AtGoal) {
        ++atGoal;
        continue;
      }
      ++counted;
      along += (t.force + s.gains.k_d * dir * 0.05).dot(dir) > 0;  // damping aside
    }
    EXPECT_LE(peak, caps.max_force + 1e-9) << c.method->name();
    ASSERT_GT(counted, 100) << c.method->name();
    EXPECT_GT(double(along) / counted, 0.9)
        << c.method->name() << " on " << GetParam() << ": " << along << "/" << counted;
    EXPECT_GT(atGoal, 0) << c.method->name() << " never reached the goal state on " << GetParam();
  }
}

// Method 3 guides along its local paths (axis-aligned legs through cell centres), not the line
// between cell centres: the probe walks the local path the method holds it on, from the init
// configuration, and must reach the goal cell with the force pulling forward on most ticks.
TEST_P(GuidedShippedScene, ProbeWalkingTheLocalChannelsReachesTheGoal) {
  test::GuidedScene s(kScenes + "/" + GetParam());
  DeviceCapabilities caps;
  ForceFilter filter;
  filter.configure(caps, 0.0);
  s.channels.reset();
  Eigen::Vector3d q = s.scene.init, v = Eigen::Vector3d::Zero();
  const double step = 0.00005;  // 5 cm/s at 1 kHz
  int along = 0, counted = 0;
  double peak = 0;
  bool reached = false;
  for (int tick = 0; tick < 2'000'000 && !reached; ++tick) {
    const auto t = s.channels.tick(q, v);
    peak = std::max(peak, filter.apply(t.force, 1e-3).norm());
    if (t.state == GuidanceState::AtGoal) {
      reached = true;
      break;
    }
    const auto pr = project(s.channels.localPath(), q);
    ++counted;
    along += (t.force - damping(v, s.gains.k_d)).dot(pr.direction) > 0;
    const Eigen::Vector3d next = pr.closest + step * pr.direction;
    v = (next - q) * 1000.0;
    q = next;
  }
  EXPECT_TRUE(reached) << "the probe did not reach the goal cell on " << GetParam();
  EXPECT_LE(peak, caps.max_force + 1e-9);
  ASSERT_GT(counted, 100);
  EXPECT_GT(double(along) / counted, 0.95) << along << "/" << counted;
  EXPECT_GT(s.channels.transitions(), 3u);
}

// Guidance keeps clearance: near a wall no method's force points into it. The probe walks what
// each method guides along and, every centimetre, steps aside in every direction to points
// within the field's reach of an obstacle; there, once the field has shaped it as the renderer
// does, the force must not push towards the nearest obstacle, judged by the exact geometry
// (the gradient of the checker's clearance). Points where that gradient, taken by central
// differences over a quarter of the reach, is not of length 1 within 5 % are not judged: there two
// obstacles are about equally near (the middle of a passage narrower than twice the reach, with
// no "into"), or the differences straddle a corner's kink and give no direction. Nor are points
// where the field's own slope is below the one-sided 0.9 (keepClearance leaves those alone): in
// 3-D, near the hole's corners, its samples (16 mm apart) cannot tell the walls apart.
TEST_P(GuidedShippedScene, ProbeNearTheWallsNeverFeelsAPushIntoThem) {
  test::GuidedScene s(kScenes + "/" + GetParam());
  CollisionChecker checker(s.scene);
  const ClearanceField field = guidanceClearance(checker);
  const double reach = field.reach(), h = 0.25 * reach;  // the exact gradient's differences
  const int dim = s.scene.dim;
  auto exactAway = [&](const Eigen::Vector3d& q) {
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (int a = 0; a < dim; ++a) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(a) * h;
      g[a] = (checker.clearance(q + e) - checker.clearance(q - e)) / (2 * h);
    }
    return g;
  };
  std::vector<Eigen::Vector3d> dirs;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = (dim == 3 ? -1 : 0); z <= (dim == 3 ? 1 : 0); ++z)
        if (x || y || z) dirs.push_back(Eigen::Vector3d(x, y, z).normalized());
  struct Case {
    GuidanceMethod* method;
    std::vector<Eigen::Vector3d> way;
  } cases[] = {{&s.path, test::resample(s.prm_path, 0.0005)},
               {&s.balls, test::resample(s.centres, 0.0005)},
               {&s.channels, test::resample(s.centres, 0.0005)}};
  for (auto& c : cases) {
    c.method->reset();
    int judged = 0, worst_at = -1;
    double worst = 1;
    for (std::size_t i = 0; i < c.way.size(); ++i) {
      const Eigen::Vector3d& q = c.way[i];
      const Eigen::Vector3d v = i + 1 < c.way.size() ? Eigen::Vector3d((c.way[i + 1] - q) * 1000.0)
                                                     : Eigen::Vector3d::Zero();
      c.method->tick(q, v);
      if (i % 20) continue;
      for (const auto& d : dirs)
        for (double t : {0.25, 0.5, 1.0, 2.0}) {
          const Eigen::Vector3d p = q + d * (t * reach);
          if (!s.scene.inBounds(p)) continue;
          const double cl = checker.clearance(p);
          if (!(cl > 0) || cl >= reach) continue;
          const Eigen::Vector3d away = exactAway(p);
          if (std::fabs(away.norm() - 1) > 0.05) continue;  // between two obstacles, or across a corner's kink
          Eigen::Vector3d slope;
          field.at(p, &slope);
          if (slope.norm() <= 0.9) continue;  // nor where the field's samples cannot tell one wall (a 3-D corner)
          std::unique_ptr<GuidanceMethod> probe;
          if (c.method == &s.path) probe = std::make_unique<PathGuidance>(s.path);
          else if (c.method == &s.balls) probe = std::make_unique<BallGuidance>(s.balls);
          else probe = std::make_unique<ChannelGuidance>(s.channels);
          const GuidanceTick gt = probe->tick(p, v);
          // Where the method must bring the hand nearer the wall than it is (a ball's centre).
          if (gt.aim.allFinite() && checker.clearance(gt.aim) < cl) continue;
          const Eigen::Vector3d f = keepClearance(field, p, gt.force, s.gains.k_w, gt.aim, Eigen::Vector3d::Zero(), 0.0,
                                                  gt.aim_on_line);
          const double n = f.norm();
          if (n < 1e-9) continue;
          ++judged;
          const double cosine = f.dot(away.normalized()) / n;
          if (cosine < worst) {
            worst = cosine;
            worst_at = int(i);
          }
          EXPECT_GE(cosine, -0.15) << c.method->name() << " on " << GetParam() << " pushes into the wall at "
                                   << p.transpose() << " (clearance " << cl << ", force " << f.transpose() << ", away "
                                   << away.transpose() << ")";
        }
    }
    EXPECT_GT(judged, 20) << c.method->name() << " on " << GetParam() << ": too few probes near a wall";
    (void)worst_at;
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, GuidedShippedScene,
                         ::testing::Values("corridor2d.xml", "maze2d.xml", "serpentine2d.xml", "hole3d.xml",
                                           "narrow2d.xml"),
                         [](const auto& info) {
                           std::string n = info.param;
                           return n.substr(0, n.find('.'));
                         });

namespace {
// A strip 0.022 m wide along x at y = 0.1 for a robot of radius 0.01: 2 mm of free width for its
// centre, y in [0.099, 0.101].
Scene stripScene() {
  return parseScene(R"(<scene name='strip' dim='2'><bounds min='0 0' max='0.2 0.2' z='0'/>
    <robot><cylinder radius='0.01' length='0.02'/></robot>
    <obstacle><box size='0.2 0.089 0.1' xyz='0.1 0.0445 0'/></obstacle>
    <obstacle><box size='0.2 0.089 0.1' xyz='0.1 0.1555 0'/></obstacle>
    <query init='0.02 0.1' goal='0.18 0.1'/></scene>)",
                    "strip");
}
}  // namespace

// A strip whose free width for the robot's centre (2 mm) holds two rows of samples (a 0.9 mm
// step): the field still reads the exact clearance and which wall is nearer, and the wall
// penalty pushes towards the middle from either side. A multilinear blend of the samples reads a
// tent's average there, with its slope pointing anywhere. Seeded; a failure prints the point.
TEST(ClearanceField, InAPassageNarrowerThanAStepTheClearanceAndItsSideAreExact) {
  const Scene scene = stripScene();
  CollisionChecker checker(scene);
  ClearanceField field;
  field.build(checker, 0.01, 0.0009);
  ASSERT_GT(field.step(), 0.0008);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0.05, 0.15), uy(0.0991, 0.1009);
  for (int k = 0; k < 400; ++k) {
    const double y = uy(rng), x = ux(rng);  // drawn last coordinate first: test_support.h, draw order
    const Eigen::Vector3d q(x, y, 0);
    if (std::fabs(q.y() - 0.1) < 5e-5) continue;  // the middle: either wall
    const double exact = checker.clearance(q);
    const ClearanceField::Nearest n = field.nearest(q);
    const double side = q.y() < 0.1 ? 1.0 : -1.0;  // away from the nearer wall
    EXPECT_NEAR(n.clearance, exact, 2e-4) << "at " << q.transpose();
    EXPECT_GT(side * n.away.y(), 0.99) << "at " << q.transpose();
    EXPECT_NEAR(n.opposite, 0.002 - exact, 2e-4) << "at " << q.transpose();
    const Eigen::Vector3d f = keepClearance(field, q, Eigen::Vector3d::Zero(), 600.0);
    EXPECT_GT(side * f.y(), 0) << "the wall penalty at " << q.transpose() << " is " << f.transpose();
  }
}

// A plate of four boxes round a square hole only a few steps of the field wider than the robot,
// as generated scenes have them: between convex parts the field never reads more clearance than
// there is, wherever the samples fall against the rim (the hole's place and width, the robot
// and the step are drawn), and in the hole and its mouth it reads no lower than the truth less
// half a grid diagonal. Before the parts' planes it read 5.4 mm here where the robot was 2.0 mm
// from the rim. Seeded; a failure prints the scene and the point.
TEST(ClearanceField, BetweenConvexPartsTheClearanceNeverReadsHighWhereverTheSamplesFall) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int scene_k = 0; scene_k < 6; ++scene_k) {
    // draw order: test_support.h
    const double step = 0.012 + 0.008 * unit(rng);
    const double free_w = 0.015 + 0.02 * unit(rng);  // the hole's width less the robot's
    const double cy = 0.45 + 0.1 * unit(rng);
    const double cx = 0.45 + 0.1 * unit(rng);
    const bool sphere = scene_k % 2 == 1;
    const double robot = 0.06;  // the robot's width: a cube's edge or a sphere's diameter
    const double w = robot + free_w;
    std::ostringstream xml;
    xml << "<scene name='plate' dim='3'><bounds min='0 0 0' max='1 1 1'/><robot>"
        << (sphere ? "<sphere radius='0.03'/>" : "<box size='0.06 0.06 0.06'/>") << "</robot>";
    auto box = [&](double x0, double x1, double y0, double y1) {
      xml << "<obstacle><box size='" << x1 - x0 << ' ' << y1 - y0 << " 0.08' xyz='" << (x0 + x1) / 2 << ' '
          << (y0 + y1) / 2 << " 0.5'/></obstacle>";
    };
    box(-0.2, cx - w / 2, -0.2, 1.2);
    box(cx + w / 2, 1.2, -0.2, 1.2);
    box(cx - w / 2, cx + w / 2, -0.2, cy - w / 2);
    box(cx - w / 2, cx + w / 2, cy + w / 2, 1.2);
    xml << "<query init='0.3 0.3 0.2' goal='0.7 0.7 0.8'/></scene>";
    const Scene scene = parseScene(xml.str(), "plate.xml");
    CollisionChecker checker(scene);
    ClearanceField field;
    const double reach = 0.015;
    field.build(checker, reach, step);
    std::uniform_real_distribution<double> around(-0.06, 0.06), height(0.38, 0.62);
    int near_rim = 0;
    for (int k = 0; k < 3000; ++k) {
      const double z = height(rng), y = cy + around(rng), x = cx + around(rng);
      const Eigen::Vector3d q(x, y, z);
      const double exact = checker.clearance(q);
      if (!(exact > 0) || exact > reach) continue;  // the penalty acts only within the reach
      const double read = field.nearest(q).clearance;
      ASSERT_LE(read, exact + 1e-4) << "scene " << scene_k << " (" << xml.str() << ") at " << q.transpose();
      if (z > 0.5 - 0.04 - robot / 2 && z < 0.5 + 0.04 + robot / 2) {  // in the mouth or the hole
        ++near_rim;
        EXPECT_GT(read, exact - 0.5 * field.slack()) << "scene " << scene_k << " at " << q.transpose();
      }
    }
    EXPECT_GT(near_rim, 50) << "scene " << scene_k;
  }
}

// peg_se3 (the SE3 slice, upright), where the hand enters the hole's mouth 1 mm from its west
// rim: the shipped field, and one at the 18 mm step the 3-D budget used to give, whose samples
// beside the mouth are all nearer the north wall.
TEST(ClearanceField, AtTheMouthOfThePegsHoleTheRimOneMillimetreAwayIsSeen) {
  const Scene scene = loadScene(kScenes + "/peg_se3.xml");
  CollisionChecker checker(scene);
  const ClearanceField shipped = guidanceClearance(checker);
  ClearanceField coarse;
  coarse.build(checker, shipped.reach(), 0.0075 * std::pow(1.25, 4));  // 18.3 mm: what 2^18 samples gave
  const ClearanceField* fields[] = {&shipped, &coarse};
  for (const ClearanceField* field : fields)
    for (const Eigen::Vector3d& q : {Eigen::Vector3d(0.481, 0.51, 0.357), Eigen::Vector3d(0.484, 0.51, 0.357)}) {
      const double exact = checker.clearance(q);
      const ClearanceField::Nearest n = field->nearest(q);
      const std::string at = "step " + std::to_string(field->step()) + ", at " + std::to_string(q.x());
      EXPECT_LE(n.clearance, exact + 1e-4) << at;
      EXPECT_NEAR(n.clearance, exact, 1e-3) << at;
      EXPECT_GT(n.away.x(), 0.9) << "away from the west rim, " << at << ": " << n.away.transpose();
    }
}

// One wall (the y = 0.09 face of a box), reach 1 cm, samples 4 mm apart (exact to 2.1 cm): a
// hand 1.8 cm from it at rest, moving along it or away from it feels nothing; one closing on it
// at 1 m/s, which at tau = 10 ms reads the clearance 1 cm nearer, is pushed back before the reach
// and has the guiding force's push into the wall taken away; within the reach the push back grows
// by k_w·tau·v_in. The reading ahead stops where the field stops being exact.
TEST(ClearanceField, AHandClosingFastOnAWallIsBrakedBeforeTheReach) {
  const Scene scene = parseScene(R"(<scene name='wall' dim='2'><bounds min='0 0' max='0.2 0.2' z='0'/>
    <robot><cylinder radius='0.01' length='0.02'/></robot>
    <obstacle><box size='0.2 0.09 0.1' xyz='0.1 0.045 0'/></obstacle>
    <query init='0.1 0.15' goal='0.1 0.18'/></scene>)",
                                 "wall");
  CollisionChecker checker(scene);
  ClearanceField field;
  field.build(checker, 0.01, 0.004);
  ASSERT_NEAR(field.slack(), 0.004 * std::sqrt(2.0), 1e-9);
  const double k_w = 600, tau = 0.01;
  const Eigen::Vector3d q(0.1, 0.118, 0);  // clearance 0.018: beyond the reach and its slack
  ASSERT_NEAR(field.nearest(q).clearance, 0.018, 5e-4);
  const Eigen::Vector3d into(0, -0.3, 0);  // a guiding force towards the wall
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0)})
    EXPECT_EQ(keepClearance(field, q, into, k_w, Eigen::Vector3d::Constant(NAN), v, tau), into) << v.transpose();
  const Eigen::Vector3d closing(0, -1.0, 0);
  const Eigen::Vector3d braked = keepClearance(field, q, into, k_w, Eigen::Vector3d::Constant(NAN), closing, tau);
  // Read 1 cm nearer: 0.008 of clearance, 0.002 within the reach: the push into it removed and
  // k_w·0.002 = 1.2 N away from it.
  EXPECT_NEAR(braked.y(), k_w * (0.01 - (0.018 - tau * 1.0)), 0.35) << braked.transpose();
  EXPECT_GT(braked.y(), 0.8);
  // Without tau (the old penalty) nothing happens there.
  EXPECT_EQ(keepClearance(field, q, into, k_w, Eigen::Vector3d::Constant(NAN), closing, 0.0), into);
  // Within the reach: the spring and the damper add.
  const Eigen::Vector3d near(0.1, 0.106, 0);  // clearance 0.006
  const double still = keepClearance(field, near, Eigen::Vector3d::Zero(), k_w).y();
  const double moving =
      keepClearance(field, near, Eigen::Vector3d::Zero(), k_w, Eigen::Vector3d::Constant(NAN), closing, tau).y();
  EXPECT_NEAR(moving - still, k_w * tau * 1.0, 0.05);
  // At 10 m/s it would read 10 cm ahead, past what the field knows: it reads 2 diagonals ahead.
  const double fast =
      keepClearance(field, q, Eigen::Vector3d::Zero(), k_w, Eigen::Vector3d::Constant(NAN), 10 * closing, tau).y();
  EXPECT_NEAR(fast, k_w * (0.01 - (0.018 - 2 * field.slack())), 0.4);
}

// A chain of balls along the lower row of 1 mm cells in a strip 2 mm wide for the robot's centre
// (the planner's channel there): the wall penalty holds the hand at the strip's middle, 0.5 mm
// above the balls' own centres, which is their home radius. The field moves each centre to the
// middle, where the penalty is nil, so a hand passing 0.05 mm above it enters every ball;
// without the field it misses them and strays. A hand found in a ball further on than the look-ahead takes up the
// thread there, but not beyond the catch-up range.
TEST(BallGuidance, TheChainFollowsTheMiddleOfAPassageWhereTheWallPenaltyHoldsTheHand) {
  const Scene scene = stripScene();
  CollisionChecker checker(scene);
  ClearanceField field;
  field.build(checker, 0.01, 0.0005);
  std::vector<Cell> chain;
  for (int k = 0; k <= 100; ++k) {
    Cell c;
    c.centre = Eigen::Vector3d(0.05 + 0.001 * k, 0.0995, 0);
    c.size = Eigen::Vector3d(0.001, 0.001, 0);
    chain.push_back(c);
  }
  GuidanceGains g;
  BallGuidance balls;
  balls.install(chain, Eigen::Vector3d(0.151, 0.1, 0), 2, g);
  balls.useClearance(&field);
  for (std::size_t j = 1; j + 1 < chain.size(); ++j) {
    ASSERT_NEAR(balls.home(j).y(), 0.1, 1e-4) << "ball " << j << " at " << chain[j].centre.transpose();
    // The hand rests there: the wall penalty is (nearly) nil at the moved centre.
    ASSERT_LT(keepClearance(field, balls.home(j), Eigen::Vector3d::Zero(), 600.0).norm(), 0.06) << "ball " << j;
  }
  // Where the cap does not bind the centre goes to the middle, not to the reach (the other wall
  // counts); where it binds (0.2 mm cells) it moves half a cell.
  auto moved = [&](double y, double w) {
    std::vector<Cell> row;
    for (int k = 0; k < 3; ++k) {
      Cell c;
      c.centre = Eigen::Vector3d(0.1 + w * k, y, 0);
      c.size = Eigen::Vector3d(w, w, 0);
      row.push_back(c);
    }
    BallGuidance m;
    m.install(row, Eigen::Vector3d(0.11, 0.1, 0), 2, g);
    m.useClearance(&field);
    return m.home(1).y();
  };
  EXPECT_NEAR(moved(0.09975, 0.001), 0.1, 1e-4);
  EXPECT_NEAR(moved(0.0995, 0.0002), 0.0996, 2e-5);
  auto walk = [&](BallGuidance& m) {
    m.reset();
    int strayed = 0;
    for (double x = 0.05; x <= 0.1505; x += 0.0001) {
      const GuidanceTick t = m.tick(Eigen::Vector3d(x, 0.10005, 0), Eigen::Vector3d::Zero());
      strayed += t.state == GuidanceState::Straying;
    }
    return strayed;
  };
  EXPECT_EQ(walk(balls), 0);
  EXPECT_GE(balls.current(), chain.size() - 3);
  BallGuidance bare;  // no field: the centres stay on the edge row
  bare.install(chain, Eigen::Vector3d(0.151, 0.1, 0), 2, g);
  EXPECT_GT(walk(bare), 100) << "the hand enters the edge row's balls from the middle without the field";
  // Catch-up: from ball 0 to ball 12 (past the look-ahead of 3), not to ball 30 (past 16 more).
  balls.reset();
  balls.tick(chain[0].centre, Eigen::Vector3d::Zero());
  ASSERT_EQ(balls.current(), 0u);
  balls.tick(balls.home(12), Eigen::Vector3d::Zero());
  EXPECT_EQ(balls.current(), 12u);
  const GuidanceTick far = balls.tick(balls.home(30), Eigen::Vector3d::Zero());
  EXPECT_EQ(balls.current(), 12u);
  EXPECT_EQ(far.state, GuidanceState::Straying);
}
