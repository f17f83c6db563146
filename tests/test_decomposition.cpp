#include <gtest/gtest.h>

#include <bit>
#include <map>
#include <random>
#include <set>

#include "ariadne/planner/decomposition.h"
#include "test_support.h"

using ariadne::CollisionChecker;
using ariadne::planner::Decomposition;
using ariadne::planner::PlanStatus;
using ariadne::planner::SdkSequence;
using ariadne::planner::Termination;

namespace {

ariadne::Scene makeScene(int dim, int depth, double deltaObstacle = 1.0, int obstacleDepth = -1) {
  std::string xml = std::string("<scene name='d' dim='") +
                    (dim == 2 ? "2'><bounds min='0 0' max='1 1' z='0.5'/>" : "3'><bounds min='0 0 0' max='1 1 1'/>") +
                    "<robot name='r'><sphere radius='0.03'/></robot>"
                    "<obstacle name='a'><box size='0.3 0.1 0.2' xyz='0.4 0.55 0.5' rpy='0 0 0.3'/></obstacle>"
                    "<obstacle name='b'><sphere radius='0.12' xyz='0.75 0.25 0.5'/></obstacle>" +
                    (dim == 2 ? std::string("<query init='0.1 0.1' goal='0.9 0.9'/>")
                              : std::string("<query init='.1 .1 .1' goal='.9 .9 .9'/>")) +
                    "<planner max-depth='" + std::to_string(depth) + "' obstacle-depth='" +
                    std::to_string(obstacleDepth < 0 ? depth : obstacleDepth) + "' delta-obstacle='" +
                    std::to_string(deltaObstacle) + "'/></scene>";
  return ariadne::parseScene(xml, "d.xml");
}

// Points on a k×k(×k) grid inside a cell, corners included.
std::vector<Eigen::Vector3d> gridIn(const Decomposition& d, std::int32_t leaf, int k) {
  std::vector<Eigen::Vector3d> pts;
  const Eigen::Vector3d c = d.centre(leaf), s = d.size(leaf);
  const int kz = d.dim() == 3 ? k : 1;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      for (int l = 0; l < kz; ++l) {
        Eigen::Vector3d p = c;
        p.x() += (i / double(k - 1) - 0.5) * s.x();
        p.y() += (j / double(k - 1) - 0.5) * s.y();
        if (d.dim() == 3) p.z() += (l / double(k - 1) - 0.5) * s.z();
        pts.push_back(p);
      }
  return pts;
}

struct Built {
  ariadne::Scene scene;
  CollisionChecker checker;
  Decomposition dec;
  explicit Built(ariadne::Scene s) : scene(s), checker(scene), dec(scene) {
    EXPECT_EQ(dec.build(checker, Termination::never()), PlanStatus::Solved);
  }
};

}  // namespace

TEST(Decomposition, CertifiedCellsAreWhollyFreeOrForbidden) {
  for (int dim : {2, 3}) {
    Built b(makeScene(dim, dim == 2 ? 7 : 5));
    int certified = 0, blocked = 0;
    for (std::int32_t i = 0; i < static_cast<std::int32_t>(b.dec.leafCount()); ++i) {
      const auto& n = b.dec.leafNode(i);
      if (!n.certified && !n.blocked) continue;
      (n.certified ? certified : blocked)++;
      for (const auto& p : gridIn(b.dec, i, 4))
        EXPECT_EQ(b.checker.inCollision(p), n.blocked) << "dim " << dim << " leaf " << i << " at " << p.transpose();
    }
    EXPECT_GT(certified, 10) << dim;
    EXPECT_GT(blocked, 1) << dim;
  }
}

TEST(Decomposition, OnlyHomogeneousCellsStopAboveMaxDepth) {
  Built b(makeScene(2, 7));
  int mixedSeen = 0;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(b.dec.leafCount()); ++i) {
    bool anyFree = false, anyHit = false;
    for (const auto& p : gridIn(b.dec, i, 5)) (b.checker.inCollision(p) ? anyHit : anyFree) = true;
    if (anyFree && anyHit) {
      ++mixedSeen;
      EXPECT_EQ(b.dec.leafNode(i).level, 7) << "a cell holding free and forbidden points was not split: leaf " << i;
    }
  }
  EXPECT_GT(mixedSeen, 20);
}

// Inside hole3d's plate (a closed mesh) cells are certified forbidden where they are found, not
// split to max-depth; the free side keeps its cells.
TEST(Decomposition, CellsInsideAClosedMeshAreCertifiedWithoutSplitting) {
  ariadne::Scene s = ariadne::loadScene(std::string(ARIADNE_SCENE_DIR) + "/hole3d.xml");
  s.planner.max_depth = 7;
  Built b(s);
  const std::int32_t inPlate = b.dec.locate(Eigen::Vector3d(0.2, 0.2, 0.5));
  ASSERT_GE(inPlate, 0);
  const auto& n = b.dec.leafNode(inPlate);
  EXPECT_TRUE(n.blocked);
  EXPECT_LT(int(n.level), 7) << "a cell inside the plate was split to max-depth";
  EXPECT_EQ(b.dec.transparency(inPlate), 0.0);
  for (const auto& q : gridIn(b.dec, inPlate, 4)) EXPECT_TRUE(b.checker.inCollision(q)) << q.transpose();
  const std::int32_t above = b.dec.locate(Eigen::Vector3d(0.2, 0.2, 0.8));
  ASSERT_GE(above, 0);
  EXPECT_GT(b.dec.transparency(above), 0.0);
}

TEST(Decomposition, CellsWithAForbiddenCentreStopAtObstacleDepth) {
  Built b(makeScene(2, 7, 1.0, 6));
  int stoppedEarly = 0;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(b.dec.leafCount()); ++i) {
    const auto& n = b.dec.leafNode(i);
    if (n.certified || n.blocked) continue;
    EXPECT_TRUE(n.level == 7 || (n.level == 6 && n.centre == 0)) << "leaf " << i << " level " << int(n.level);
    if (n.level == 6) {
      ++stoppedEarly;
      EXPECT_TRUE(b.checker.inCollision(b.dec.centre(i)));
      EXPECT_LT(b.dec.transparency(i), 1.0);  // never passable under Δ_obstacle = 1
    }
  }
  EXPECT_GT(stoppedEarly, 10);
}

TEST(Decomposition, TransparencyIsTheShareOfFreeProbes) {
  // Probes of a deepest cell: its centre, then its own samples of the deterministic sequence.
  ariadne::Scene scene = makeScene(2, 6, 0.5);
  Built b(scene);
  SdkSequence sdk(2);
  const int lattice = 6 + 3;
  int mixed = 0;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(b.dec.leafCount()); ++i) {
    const auto& n = b.dec.leafNode(i);
    if (n.certified || n.blocked) continue;
    ASSERT_EQ(n.level, 6);
    int known = 1, freeCount = b.checker.inCollision(b.dec.centre(i)) ? 0 : 1;
    for (std::uint64_t bits = n.probed; bits; bits &= bits - 1) {
      const int j = std::countr_zero(bits);
      ariadne::planner::CellIndex idx{n.idx[0], n.idx[1]};
      const std::uint64_t k = sdk.firstSample(idx, 6) + (std::uint64_t(j) << (2 * 6));
      const auto u = sdk.point(k, lattice);
      const Eigen::Vector3d q(u[0], u[1], 0);
      EXPECT_TRUE((ariadne::Cell{b.dec.centre(i), b.dec.size(i)}.contains(q, 2))) << "sample outside its cell";
      const bool isFree = !b.checker.inCollision(q);
      EXPECT_EQ(isFree, (n.free >> j) & 1u) << "leaf " << i << " sample " << j;
      ++known;
      freeCount += isFree;
    }
    EXPECT_DOUBLE_EQ(b.dec.transparency(i), double(freeCount) / known);
    if (freeCount > 0 && freeCount < known) ++mixed;
  }
  EXPECT_GT(mixed, 5);
}

TEST(Decomposition, SamplesAreCheckedLazily) {
  // With Δ_obstacle = 1 a deepest cell is C_O at its first forbidden probe: nothing is checked after it.
  Built b(makeScene(2, 7, 1.0));
  const int m = b.dec.samplesPerCell();
  std::uint64_t eager = 0;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(b.dec.leafCount()); ++i) {
    const auto& n = b.dec.leafNode(i);
    if (n.certified || n.blocked) continue;
    eager += m;
    if (n.centre == 0) {
      EXPECT_EQ(n.probed, 0u) << "samples checked in a cell whose centre already decided it";
      continue;
    }
    const std::uint64_t forbidden = n.probed & ~n.free;
    if (forbidden) {
      EXPECT_EQ(std::popcount(forbidden), 1);
      EXPECT_EQ(64 - std::countl_zero(n.probed), 64 - std::countl_zero(forbidden)) << "checked past a forbidden sample";
    } else {
      EXPECT_EQ(std::popcount(n.probed), m);
    }
  }
  EXPECT_LT(b.dec.stats().collision_queries, eager);
}

namespace {

// Every leaf's neighbours are the leaves sharing a face with it (brute force over all pairs), and
// conductances are symmetric; returns how many shared faces join cells of different sizes.
int expectNeighboursMatchGeometry(const Decomposition& d) {
  const int dim = d.dim();
  const auto L = static_cast<std::int32_t>(d.leafCount());
  int differentSizes = 0;
  for (std::int32_t i = 0; i < L; ++i) {
    std::set<std::int32_t> listed(d.neighbours(i).begin(), d.neighbours(i).end());
    EXPECT_EQ(listed.size(), d.neighbours(i).size()) << "duplicate neighbour";
    const Eigen::Vector3d ci = d.centre(i), si = d.size(i);
    for (std::int32_t j = 0; j < L; ++j) {
      if (j == i) continue;
      const Eigen::Vector3d cj = d.centre(j), sj = d.size(j);
      int touching = 0, overlapping = 0;
      for (int a = 0; a < dim; ++a) {
        const double gap = std::fabs(ci[a] - cj[a]) - 0.5 * (si[a] + sj[a]);
        if (std::fabs(gap) < 1e-12) ++touching;
        else if (gap < 0) ++overlapping;
      }
      const bool shareFace = touching == 1 && overlapping == dim - 1;
      EXPECT_EQ(shareFace, listed.count(j) == 1) << "dim " << dim << " leaves " << i << ", " << j;
      if (shareFace && si.x() != sj.x()) ++differentSizes;
    }
    auto nb = d.neighbours(i);
    auto cd = d.conductances(i);
    for (std::size_t e = 0; e < nb.size(); ++e) {
      auto back = d.neighbours(nb[e]);
      auto it = std::find(back.begin(), back.end(), i);
      if (it == back.end()) {
        ADD_FAILURE() << "leaf " << nb[e] << " does not list " << i << " back";
        continue;
      }
      EXPECT_DOUBLE_EQ(d.conductances(nb[e])[it - back.begin()], cd[e]);
    }
    EXPECT_EQ(d.locate(ci), i) << "leaf " << i << " is not the one its centre finds";
  }
  return differentSizes;
}

}  // namespace

TEST(Decomposition, NeighboursAcrossSizesMatchGeometry) {
  for (int dim : {2, 3}) {
    Built b(makeScene(dim, dim == 2 ? 6 : 4));
    EXPECT_GT(expectNeighboursMatchGeometry(b.dec), 10) << "the scene should exercise neighbours of different sizes";
  }
}

// A tree capped at depth 3, then refined in place round by round (some of its undecided leaves,
// one or two levels at a time): its graph, updated only around the refined leaves, is the one the
// geometry gives, and the leaves that were not refined keep their ids and their faces.
TEST(Decomposition, ARefinedTreesGraphMatchesGeometryAndKeepsTheOtherLeaves) {
  for (int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    const ariadne::Scene scene = makeScene(dim, dim == 2 ? 7 : 5);
    CollisionChecker checker(scene);
    CollisionChecker* one[] = {&checker};
    Decomposition d(scene);
    ASSERT_EQ(d.build(one, Termination::never(), 3), PlanStatus::Solved);
    for (int round = 0; round < 4; ++round) {
      std::vector<std::int32_t> split;
      std::vector<std::pair<std::int32_t, std::vector<std::int32_t>>> kept;  // leaf, its node's neighbours' nodes
      for (std::size_t l = 0; l < d.leafCount(); ++l) {
        const auto leaf = static_cast<std::int32_t>(l);
        if (d.leafNode(leaf).capped && l % 3 == std::size_t(round % 3)) split.push_back(leaf);
      }
      if (split.empty()) break;
      for (std::size_t l = 0; l < d.leafCount(); l += 7) {
        const auto leaf = static_cast<std::int32_t>(l);
        if (d.leafNode(leaf).capped) continue;
        std::vector<std::int32_t> nodes;
        for (const std::int32_t j : d.neighbours(leaf)) nodes.push_back(d.leafNodeIndex(j));
        kept.emplace_back(d.leafNodeIndex(leaf), nodes);
      }
      ASSERT_EQ(d.refine(one, split, Termination::never(), 1 + round % 2), PlanStatus::Solved);
      expectNeighboursMatchGeometry(d);
      for (const auto& [node, nodes] : kept) {
        const std::int32_t leaf = d.node(node).leaf;
        ASSERT_GE(leaf, 0);
        ASSERT_EQ(d.leafNodeIndex(leaf), node) << "an unrefined leaf changed its id";
        std::set<std::int32_t> now;
        for (const std::int32_t j : d.neighbours(leaf)) now.insert(d.leafNodeIndex(j));
        // Its neighbours are the ones it had, or the leaves below those that were refined.
        for (const std::int32_t n : now) {
          std::int32_t up = n;
          while (up >= 0 && std::find(nodes.begin(), nodes.end(), up) == nodes.end()) up = d.node(up).parent;
          EXPECT_GE(up, 0) << "a new neighbour that is not below an old one";
        }
      }
    }
  }
}

TEST(Decomposition, LocateFindsTheContainingLeaf) {
  Built b(makeScene(3, 5));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 2000; ++t) {
    const double z = u(rng), y = u(rng), x = u(rng);  // last coordinate first: test_support.h, draw order
    Eigen::Vector3d q(x, y, z);
    const auto leaf = b.dec.locate(q);
    ASSERT_GE(leaf, 0);
    EXPECT_TRUE((ariadne::Cell{b.dec.centre(leaf), b.dec.size(leaf)}.contains(q, 3))) << q.transpose();
  }
  EXPECT_EQ(b.dec.locate({1.5, 0.5, 0.5}), Decomposition::kNone);
  EXPECT_GE(b.dec.locate({1.0, 1.0, 1.0}), 0);  // the closed upper bound belongs to the model
}

TEST(Decomposition, RefusesToGrowPastMaxCells) {
  ariadne::Scene s = makeScene(2, 8);
  s.planner.max_cells = 200;
  CollisionChecker c(s);
  Decomposition d(s);
  EXPECT_EQ(d.build(c, Termination::never()), PlanStatus::TooManyCells);
}

TEST(Decomposition, HonoursTermination) {
  ariadne::Scene s = makeScene(2, 8);
  CollisionChecker c(s);
  Decomposition d(s);
  EXPECT_EQ(d.build(c, Termination::after(std::chrono::seconds(0))), PlanStatus::Timeout);
}
