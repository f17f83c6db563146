// Primitives, safety filter, local paths and the three methods, against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>

#include "ariadne/guidance/ball_guidance.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/local_path.h"
#include "ariadne/guidance/path_guidance.h"
#include "ariadne/guidance/primitives.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/guidance/safety.h"

using namespace ariadne;
using namespace ariadne::guidance;

namespace {

Cell cell(double x, double y, double w, double z = 0, double wz = 0, CellClass cls = CellClass::Free, double U = 0) {
  Cell c;
  c.centre = Vec3(x, y, z);
  c.size = Vec3(w, w, wz);
  c.cls = cls;
  c.potential = U;
  c.transparency = cls == CellClass::Obstacle ? 0 : 1;
  return c;
}

void expectVec(const Vec3& a, const Vec3& b, double tol = 1e-12) {
  EXPECT_NEAR((a - b).norm(), 0.0, tol) << "got " << a.transpose() << ", expected " << b.transpose();
}

}  // namespace

TEST(Primitives, DirectedForceEq1) {
  expectVec(directedForce(true, Vec3(0, 1, 0), 2.5), Vec3(0, 2.5, 0));
  expectVec(directedForce(false, Vec3(0, 1, 0), 2.5), Vec3::Zero());
}

TEST(Primitives, PointAttractionEq2) {
  // q = (0,0), p = (0.03, 0.04): v_t = (0.03, 0.04), d_t = 0.05.
  expectVec(pointAttraction(Vec3::Zero(), Vec3(0.03, 0.04, 0), 100, 0.05), Vec3(3, 4, 0));
  expectVec(pointAttraction(Vec3::Zero(), Vec3(0.03, 0.04, 0), 100, 0.049), Vec3::Zero());
}

TEST(Primitives, SegmentAttractionEq3) {
  // Segment (0,0)-(1,0); q = (0.25, 0.02): projection (0.25, 0), v_f = (0, -0.02).
  expectVec(segmentAttraction(Vec3(0.25, 0.02, 0), Vec3::Zero(), Vec3(1, 0, 0), 200, 0.05), Vec3(0, -4, 0));
  EXPECT_DOUBLE_EQ(projectOnSegment(Vec3(0.25, 0.02, 0), Vec3::Zero(), Vec3(1, 0, 0)).L, 0.25);
  // Beyond the end the nearest point is the end: L = 1.5, v_f = (1,0) - (1.5, 0.02).
  expectVec(segmentAttraction(Vec3(1.5, 0.02, 0), Vec3::Zero(), Vec3(1, 0, 0), 10, 1.0), Vec3(-5, -0.2, 0));
  expectVec(segmentAttraction(Vec3(0.25, 0.2, 0), Vec3::Zero(), Vec3(1, 0, 0), 200, 0.05), Vec3::Zero());
}

TEST(Primitives, AttractingBallEq4) {
  const Vec3 c(1, 0, 0);
  expectVec(attractingBall(Vec3(0.95, 0, 0), c, 0.1, 0.3, 2, 50), Vec3::Zero());  // inside B_i
  expectVec(attractingBall(Vec3(0.8, 0, 0), c, 0.1, 0.3, 2, 50), Vec3(2, 0, 0));  // between: k_b
  expectVec(attractingBall(Vec3(0.5, 0, 0), c, 0.1, 0.3, 2, 50),
            Vec3(2 + 50 * 0.4, 0, 0));  // outside: k_b + k_o(d - r_i)
}

TEST(Primitives, DampingOpposesVelocity) { expectVec(damping(Vec3(0.1, -0.2, 0), 3), Vec3(-0.3, 0.6, 0)); }

TEST(Safety, GainsAreCheckedAgainstTheDevice) {
  DeviceCapabilities caps;
  GuidanceGains g;
  EXPECT_NO_THROW(checkGains(g, caps));
  g.k_c = caps.max_stiffness * 2;
  EXPECT_THROW(checkGains(g, caps), std::invalid_argument);
  g = {};
  g.k_d = caps.max_damping + 1;
  EXPECT_THROW(checkGains(g, caps), std::invalid_argument);
  g = {};
  g.k_g = NAN;
  EXPECT_THROW(checkGains(g, caps), std::invalid_argument);
}

TEST(Safety, FilterSaturatesRateLimitsAndZeroesNonFinite) {
  DeviceCapabilities caps;
  caps.max_force = 2.0;
  caps.max_force_rate = 100.0;  // 0.1 N per 1 ms tick
  ForceFilter f;
  f.configure(caps, 0.0);
  const double dt = 1e-3;
  Vec3 out = f.apply(Vec3(10, 0, 0), dt);
  EXPECT_NEAR(out.x(), 0.1, 1e-12);  // rate limited from zero
  EXPECT_TRUE(f.lastFlags() & kFilterRateLimited);
  for (int i = 0; i < 100; ++i) out = f.apply(Vec3(10, 0, 0), dt);
  EXPECT_NEAR(out.norm(), 2.0, 1e-12);  // saturated at max_force
  EXPECT_TRUE(f.lastFlags() & kFilterSaturated);
  out = f.apply(Vec3(NAN, 0, 0), dt);
  EXPECT_TRUE(out.allFinite());
  EXPECT_TRUE(f.lastFlags() & kFilterNonFinite);
  EXPECT_NEAR(out.x(), 1.9, 1e-12);  // towards zero, no faster than the rate limit
  for (int i = 0; i < 30; ++i) out = f.apply(Vec3(INFINITY, 0, 0), dt);
  EXPECT_EQ(out.norm(), 0.0);
}

TEST(Safety, EngageRampStartsFromZero) {
  DeviceCapabilities caps;
  caps.max_force_rate = 1e9;
  ForceFilter f;
  f.configure(caps, 0.1);
  f.engage();
  const Vec3 target(1, 0, 0);
  double prev = 0;
  for (int i = 1; i <= 100; ++i) {
    const double x = f.apply(target, 1e-3).x();
    EXPECT_GE(x, prev - 1e-15);
    prev = x;
    if (i == 50) {
      EXPECT_NEAR(x, 0.5, 1e-9);  // smoothstep midpoint
    }
  }
  EXPECT_NEAR(prev, 1.0, 1e-12);
  EXPECT_THROW(f.configure(DeviceCapabilities{.max_force = 0}, 0.1), std::invalid_argument);
}

TEST(LocalSegment, Eqs7To11WithTheNextCellLarger) {
  // c_c 0.1 wide at (0.05, 0.05); c_n 0.2 wide at (0.2, 0.1): v_d = (0.15, 0.05), axis +x.
  const auto s = localSegment(cell(0.05, 0.05, 0.1), cell(0.2, 0.1, 0.2), 2);
  expectVec(s.v_m, Vec3(1, 0, 0));
  expectVec(s.p_s, Vec3(0.05, 0.05, 0));         // c_s = c_c (w_n >= w_c)
  expectVec(s.P_l, Vec3(0.0, 0.05, 0));          // p_c - w_c/2 v_m
  expectVec(s.P_h, Vec3(0.05 + 0.15, 0.05, 0));  // p_c + (w_c + w_n)/2 v_m
}

TEST(LocalSegment, Eqs7To11WithTheNextCellSmaller) {
  // c_c 0.2 wide at (0.1, 0.1); c_n 0.1 wide below it at (0.05, -0.05): axis -y, c_s = c_n.
  const auto s = localSegment(cell(0.1, 0.1, 0.2), cell(0.05, -0.05, 0.1), 2);
  expectVec(s.v_m, Vec3(0, -1, 0));
  expectVec(s.p_s, Vec3(0.05, -0.05, 0));
  expectVec(s.P_l, Vec3(0.05, -0.05 + 0.25, 0));  // p_s - (w_c + w_s/2) v_m
  expectVec(s.P_h, Vec3(0.05, -0.05, 0));         // p_s
}

TEST(LocalPath, EveryJoinCase) {
  // Previous segment along +x through y = 0.05; cells 0.1 wide, in a 3-D model.
  const Cell c0 = cell(0.05, 0.05, 0.1, 0.05, 0.1), c1 = cell(0.15, 0.05, 0.1, 0.05, 0.1);
  const auto prev = localSegment(c0, c1, 3);
  // Collinear parallel: the next pair continues along +x on the same line.
  {
    const auto cur = localSegment(c1, cell(0.25, 0.05, 0.1, 0.05, 0.1), 3);
    const auto p = joinPath(prev, cur, c1);
    EXPECT_EQ(p.kind, JoinKind::CollinearParallel);
    ASSERT_EQ(p.count, 2);
    expectVec(p.points[0], prev.P_l);
    expectVec(p.points[1], cur.P_h);
  }
  // Coplanar perpendicular: turning to +y from c1: the lines meet at c1's centre.
  {
    const auto cur = localSegment(c1, cell(0.15, 0.15, 0.1, 0.05, 0.1), 3);
    const auto p = joinPath(prev, cur, c1);
    EXPECT_EQ(p.kind, JoinKind::CoplanarPerpendicular);
    ASSERT_EQ(p.count, 3);
    expectVec(p.points[1], Vec3(0.15, 0.05, 0.05));
  }
  // Coplanar parallel: c1 is large (0.2) and the next cell, small, sits off its centre line.
  {
    const Cell big = cell(0.2, 0.1, 0.2, 0.1, 0.2);
    const auto prevToBig = localSegment(c0, big, 3);                          // p_s = c0 centre (c0 smaller), y = 0.05
    const auto cur = localSegment(big, cell(0.35, 0.15, 0.1, 0.05, 0.1), 3);  // c_s = next, y = 0.15
    const auto p = joinPath(prevToBig, cur, big);
    EXPECT_EQ(p.kind, JoinKind::CoplanarParallel);
    ASSERT_EQ(p.count, 4);
    expectVec(p.points[1], Vec3(0.2, 0.05, 0.05));  // τ_lo enlarged to c_c's centre along x
    expectVec(p.points[2], Vec3(0.2, 0.15, 0.05));  // the auxiliary segment along y
    expectVec(p.points[3], cur.P_h);
  }
  // Non-coincident parallel: offset in y and z.
  {
    const Cell big = cell(0.2, 0.1, 0.2, 0.1, 0.2);
    const auto prevToBig = localSegment(c0, big, 3);
    const auto cur = localSegment(big, cell(0.35, 0.15, 0.1, 0.15, 0.1), 3);
    const auto p = joinPath(prevToBig, cur, big);
    EXPECT_EQ(p.kind, JoinKind::NonCoincidentParallel);
    ASSERT_EQ(p.count, 5);
    expectVec(p.points[3], Vec3(0.2, 0.15, 0.15));
  }
  // Non-coplanar perpendicular: from the big cell up +z through a small cell off both lines.
  {
    const Cell big = cell(0.2, 0.1, 0.2, 0.1, 0.2);
    const auto prevToBig = localSegment(c0, big, 3);                          // along x at y 0.05, z 0.05
    const auto cur = localSegment(big, cell(0.25, 0.15, 0.1, 0.25, 0.1), 3);  // along z at x 0.25, y 0.15
    const auto p = joinPath(prevToBig, cur, big);
    EXPECT_EQ(p.kind, JoinKind::NonCoplanarPerpendicular);
    ASSERT_EQ(p.count, 4);
    expectVec(p.points[1], Vec3(0.25, 0.05, 0.05));  // on τ_lo level with τ_lc
    expectVec(p.points[2], Vec3(0.25, 0.15, 0.05));  // along the third axis onto τ_lc
  }
}

TEST(LocalPath, PastACornerTheNextPieceLeads) {
  LocalPath p;
  p.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0)};
  p.count = 3;
  const auto pr = project(p, Vec3(1.002, 0, 0));  // just beyond the corner
  expectVec(pr.closest, Vec3(1, 0, 0));
  expectVec(pr.direction, Vec3(0, 1, 0));
  EXPECT_EQ(pr.piece, 1);
  EXPECT_LT(project(p, Vec3(0.5, -0.1, 0)).L_first, 1.0);
}

namespace {
bool inside(const Cell& c, const Vec3& q, double tol = 1e-12) {
  for (int a = 0; a < 2; ++a)
    if (std::fabs(q[a] - c.centre[a]) > 0.5 * c.size[a] + tol) return false;
  return true;
}
}  // namespace

TEST(PortalPath, CrossesEachDoorwayInItsMiddleAndStaysInTheChannel) {
  // A big cell, a small one at the top edge of its right face, then a big one again: the paper's
  // path steps sideways twice; the portal path crosses both small faces at their middle.
  const Cell a = cell(0.1, 0.1, 0.2), b = cell(0.225, 0.175, 0.05), c = cell(0.35, 0.1, 0.2);
  EXPECT_NEAR((faceMiddle(a, b, 2) - Vec3(0.2, 0.175, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((faceMiddle(b, c, 2) - Vec3(0.25, 0.175, 0)).norm(), 0, 1e-12);
  const LocalPath p = portalPath(&a, b, c, nullptr, 2);
  ASSERT_GE(p.count, 2);
  EXPECT_EQ(p.kind, JoinKind::Portal);
  expectVec(p.points[0], a.centre);
  expectVec(p.points[std::size_t(p.count - 1)], c.centre);
  // Every piece lies in one of the three cells (sampled), and the doorways are crossed inside
  // the small faces.
  for (int k = 0; k + 1 < p.count; ++k)
    for (int s = 0; s <= 50; ++s) {
      const Vec3 q = p.points[std::size_t(k)] + (p.points[std::size_t(k) + 1] - p.points[std::size_t(k)]) * (s / 50.0);
      EXPECT_TRUE(inside(a, q) || inside(b, q) || inside(c, q)) << "piece " << k << " at " << q.transpose();
    }
  double len = 0;
  for (int k = 0; k + 1 < p.count; ++k) len += (p.points[std::size_t(k) + 1] - p.points[std::size_t(k)]).norm();
  EXPECT_LT(len, 0.1 + 0.05 + 0.1 + 0.075 + 0.075);  // shorter than stepping up and down again
}

TEST(PortalPath, PulledTautWhereTheFacesAllowAndNotWhereTheyDoNot) {
  // Equal cells in a row: one straight piece from the previous centre to the last face (or, when
  // the channel ends, to the last cell's centre).
  const Cell a = cell(0.05, 0.05, 0.1), b = cell(0.15, 0.05, 0.1), c = cell(0.25, 0.05, 0.1), d = cell(0.35, 0.05, 0.1);
  const Cell d2 = cell(0.45, 0.05, 0.1);
  const LocalPath straight = portalPath(&a, b, c, &d, 2, &d2);
  ASSERT_EQ(straight.count, 2);
  expectVec(straight.points[1], Vec3(0.4, 0.05, 0));
  const LocalPath ending = portalPath(&a, b, c, &d, 2);
  ASSERT_EQ(ending.count, 2);
  expectVec(ending.points[1], d.centre);
  // A turn: from a to b, then up into e; the corner point (b's upper face) stays.
  const Cell e = cell(0.15, 0.15, 0.1);
  const LocalPath turn = portalPath(&a, b, e, nullptr, 2);
  ASSERT_GE(turn.count, 3);
  for (int k = 0; k + 1 < turn.count; ++k)
    for (int s = 0; s <= 50; ++s) {
      const Vec3 q = turn.points[std::size_t(k)] +
                     (turn.points[std::size_t(k) + 1] - turn.points[std::size_t(k)]) * (s / 50.0);
      EXPECT_TRUE(inside(a, q) || inside(b, q) || inside(e, q)) << "piece " << k << " at " << q.transpose();
    }
}

TEST(PortalPath, ATurnIsCutAsCloseAsTheFacesAllow) {
  // Up from a into b, then right through c and d, cells of 0.1. The straight way from a's centre
  // misses the faces' middle halves, so the path bends; through the face middles it bends at
  // them (22 % longer than straight), crossing each face at the edge of its middle half nearest
  // the straight way it bends less (under 10 %).
  const Cell a = cell(0.05, 0.05, 0.1), b = cell(0.05, 0.15, 0.1), c = cell(0.15, 0.15, 0.1), d = cell(0.25, 0.15, 0.1);
  const LocalPath p = portalPath(&a, b, c, &d, 2);
  ASSERT_GE(p.count, 3);
  double len = 0;
  for (int k = 0; k + 1 < p.count; ++k) len += (p.points[std::size_t(k) + 1] - p.points[std::size_t(k)]).norm();
  const double straight = (p.points[std::size_t(p.count - 1)] - p.points[0]).norm();
  EXPECT_LT(len, 1.1 * straight);
  for (int k = 0; k + 1 < p.count; ++k)
    for (int s = 0; s <= 50; ++s) {
      const Vec3 q = p.points[std::size_t(k)] + (p.points[std::size_t(k) + 1] - p.points[std::size_t(k)]) * (s / 50.0);
      EXPECT_TRUE(inside(a, q) || inside(b, q) || inside(c, q) || inside(d, q))
          << "piece " << k << " at " << q.transpose();
    }
  // The doorway from a into b is crossed within the middle half of its face.
  for (int k = 0; k + 1 < p.count; ++k) {
    const Vec3 &u = p.points[std::size_t(k)], &v = p.points[std::size_t(k) + 1];
    if ((u.y() - 0.1) * (v.y() - 0.1) > 0 || u.y() == v.y()) continue;
    const double x = u.x() + (0.1 - u.y()) / (v.y() - u.y()) * (v.x() - u.x());
    EXPECT_GE(x, 0.025 - 1e-12);
    EXPECT_LE(x, 0.075 + 1e-12);
  }
}

TEST(PathGuidance, SegmentPointAndHandOverEqs5To8) {
  GuidanceGains g;
  g.k_d = 0;
  PathGuidance m;
  m.install({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0)}, g);
  // In R_sa: k_f v_f + k_dir u_d.
  auto t = m.tick(Vec3(0.5, 0.01, 0), Vec3::Zero());
  expectVec(t.force, Vec3(g.k_dir, -g.k_f * 0.01, 0), 1e-9);
  EXPECT_EQ(m.segment(), 0u);
  // Outside the corner (L_sa > 1, L_sb < 0): R_p, pulled to the vertex.
  t = m.tick(Vec3(1.02, -0.01, 0), Vec3::Zero());
  expectVec(t.force, g.k_t * Vec3(-0.02, 0.01, 0), 1e-9);
  // Inside R_sb: segment sb takes over.
  t = m.tick(Vec3(1.01, 0.3, 0), Vec3::Zero());
  EXPECT_EQ(m.segment(), 1u);
  expectVec(t.force, Vec3(-g.k_f * 0.01, g.k_dir, 0), 1e-9);
  // Past the last vertex: the goal snap.
  t = m.tick(Vec3(1.0, 1.03, 0), Vec3::Zero());
  EXPECT_EQ(t.state, GuidanceState::AtGoal);
  expectVec(t.force, g.k_t * Vec3(0, -0.03, 0), 1e-9);
  EXPECT_THROW(m.install({Vec3::Zero()}, g), std::invalid_argument);
  // The directed force fades as local channels' F_g does: full to v_g, none from 2·v_g.
  PathGuidance fast;
  fast.install({Vec3(0, 0, 0), Vec3(1, 0, 0)}, g);
  EXPECT_NEAR(fast.tick(Vec3(0.5, 0, 0), Vec3(g.v_g, 0, 0)).parts.goal.x(), g.k_dir, 1e-12);
  EXPECT_NEAR(fast.tick(Vec3(0.5, 0, 0), Vec3(1.5 * g.v_g, 0, 0)).parts.goal.x(), 0.5 * g.k_dir, 1e-12);
  EXPECT_NEAR(fast.tick(Vec3(0.5, 0, 0), Vec3(2 * g.v_g, 0, 0)).parts.goal.x(), 0.0, 1e-12);
  EXPECT_NEAR(fast.tick(Vec3(0.5, 0, 0), Vec3(-2 * g.v_g, 0, 0)).parts.goal.x(), g.k_dir, 1e-12);
}

TEST(BallGuidance, Eq9AndTheHomeBallTransition) {
  GuidanceGains g;
  g.k_d = 0.5;
  BallGuidance m;
  // Cells 0.1 wide along x: B_home^1 radius 0.05, B_next^0 radius 0.1 + 0.05 = 0.15 around (0.15, 0.05).
  m.install({cell(0.05, 0.05, 0.1), cell(0.15, 0.05, 0.1), cell(0.25, 0.05, 0.1)}, Vec3(0.27, 0.05, 0), 2, g);
  const Vec3 v(0.1, 0, 0);
  auto t = m.tick(Vec3(0.05, 0.05, 0), v);  // d = 0.1, inside B_next, outside B_home^1
  expectVec(t.force, Vec3(g.k_b, 0, 0) - g.k_d * v, 1e-12);
  t = m.tick(Vec3(0.15, 0.25, 0), v);  // d = 0.2 > 0.15: spring on top
  expectVec(t.force, (g.k_b + g.k_o * 0.05) * Vec3(0, -1, 0) - g.k_d * v, 1e-9);
  t = m.tick(Vec3(0.16, 0.05, 0), v);  // inside B_home^1: cell 1 becomes current, pull to cell 2
  EXPECT_EQ(m.current(), 1u);
  expectVec(t.force, Vec3(g.k_b, 0, 0) - g.k_d * v, 1e-12);
  t = m.tick(Vec3(0.25, 0.05, 0), Vec3::Zero());  // the goal cell: snap to the goal vertex
  EXPECT_EQ(t.state, GuidanceState::AtGoal);
  expectVec(t.force, g.k_t * Vec3(0.02, 0, 0), 1e-9);
}

// A 4×3 grid of 0.1 cells: a channel along the bottom row, one C_O cell above the second.
class ChannelFsm : public ::testing::Test {
 protected:
  void SetUp() override {
    m.dim = 2;
    m.lo = Vec3(0, 0, 0);
    m.hi = Vec3(0.4, 0.3, 0);
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) {
        const bool obstacle = x == 1 && y == 1;
        const double U = (3 - x) + y;  // falls towards the bottom-right goal
        m.cells.push_back(cell(0.05 + 0.1 * x, 0.05 + 0.1 * y, 0.1, 0, 0,
                               obstacle ? CellClass::Obstacle : (y == 0 ? CellClass::Channel : CellClass::Free), U));
      }
    auto id = [](int x, int y) { return y * 4 + x; };
    m.adj_offset = {0};
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) {
        if (x > 0) m.adj.push_back(id(x - 1, y));
        if (x < 3) m.adj.push_back(id(x + 1, y));
        if (y > 0) m.adj.push_back(id(x, y - 1));
        if (y < 2) m.adj.push_back(id(x, y + 1));
        m.adj_offset.push_back(static_cast<std::int32_t>(m.adj.size()));
      }
    m.goal_cell = id(3, 0);
    m.goal = Vec3(0.37, 0.05, 0);
    g.k_d = 0;
    g.paper_local_paths = true;  // the paper's FSM on the paper's local paths; portals below
    fsm.install(&m, g);
  }
  CellModel m;
  GuidanceGains g;
  ChannelGuidance fsm;
};

TEST_F(ChannelFsm, AcquireAndTrack) {
  auto t = fsm.tick(Vec3(0.05, 0.06, 0), Vec3::Zero());
  EXPECT_EQ(t.state, GuidanceState::Tracking);
  EXPECT_EQ(t.cell, 0);
  EXPECT_EQ(t.next, 1);
  // F_g along +x, F_c back to the path at y = 0.05.
  expectVec(t.force, Vec3(g.k_g, -g.k_c * 0.01, 0), 1e-9);
}

TEST_F(ChannelFsm, EnteringTheNextCellAdvancesAndJoinsThePaths) {
  fsm.tick(Vec3(0.05, 0.05, 0), Vec3::Zero());
  auto t = fsm.tick(Vec3(0.12, 0.05, 0), Vec3::Zero());
  EXPECT_EQ(t.state, GuidanceState::Tracking);
  EXPECT_EQ(fsm.previousCell(), 0);
  EXPECT_EQ(fsm.currentCell(), 1);
  EXPECT_EQ(fsm.nextCell(), 2);
  EXPECT_EQ(fsm.localPath().kind, JoinKind::CollinearParallel);
  // Stepping back into the previous cell while on the path keeps tracking (τ_lo is kept).
  t = fsm.tick(Vec3(0.08, 0.05, 0), Vec3::Zero());
  EXPECT_EQ(t.state, GuidanceState::Tracking);
  EXPECT_EQ(fsm.currentCell(), 1);
}

TEST_F(ChannelFsm, StrayingIntoAnotherFreeNeighbourIsPushedBack) {
  fsm.tick(Vec3(0.25, 0.05, 0), Vec3::Zero());           // acquire cell 2
  auto t = fsm.tick(Vec3(0.25, 0.12, 0), Vec3::Zero());  // into free cell (2,1), 0.02 above c_c
  EXPECT_EQ(t.state, GuidanceState::Straying);
  EXPECT_EQ(fsm.currentCell(), 2);
  // F_g + F_c (0.07 above the path) + F_r linear (0.02 out of the cell).
  expectVec(t.force, Vec3(g.k_g, -g.k_c * 0.07 - g.k_r * 0.02, 0), 1e-9);
}

// A hand that goes on beside the channel (the far side of a wide corridor) into a wholly free
// neighbour nearer the goal is led on from there, as the harmonic function leads from any cell;
// pulled back into the cell it left, it would be held against its own way on. Back uphill, or
// into a cell that may hold a wall, it strays.
TEST_F(ChannelFsm, OnBesideTheChannelIntoACellNearerTheGoalTheHandIsLedOnFromThere) {
  m.cells[9].transparency = 0.5;  // (1,2) may hold a wall: strayed into, as eq. 24 has it
  fsm.tick(Vec3(0.05, 0.25, 0), Vec3::Zero());
  EXPECT_EQ(fsm.tick(Vec3(0.12, 0.25, 0), Vec3::Zero()).state, GuidanceState::Straying);
  EXPECT_EQ(fsm.currentCell(), 8);
  m.cells[9].transparency = 1.0;
  fsm.reset();
  fsm.tick(Vec3(0.05, 0.25, 0), Vec3::Zero());  // acquire (0,2), U = 5
  ASSERT_EQ(fsm.currentCell(), 8);
  ASSERT_EQ(fsm.nextCell(), 4);                          // (0,1), U = 4: the lower id of a tie
  auto t = fsm.tick(Vec3(0.12, 0.25, 0), Vec3::Zero());  // into (1,2), U = 4: beside, not next
  EXPECT_EQ(t.state, GuidanceState::Tracking);
  EXPECT_EQ(fsm.currentCell(), 9);
  EXPECT_TRUE(t.parts.repulsion.isZero());
  t = fsm.tick(Vec3(0.08, 0.25, 0), Vec3::Zero());  // back into (0,2), U = 5
  EXPECT_EQ(fsm.currentCell(), 9);
  EXPECT_NE(t.state, GuidanceState::Tracking);
  EXPECT_GT(t.parts.repulsion.x(), 0);  // pushed on into (1,2) again
}

TEST_F(ChannelFsm, IntoAnObstacleCellIsACubicPenalty) {
  fsm.tick(Vec3(0.15, 0.05, 0), Vec3::Zero());           // cell 1
  auto t = fsm.tick(Vec3(0.15, 0.13, 0), Vec3::Zero());  // into the C_O cell above it
  EXPECT_EQ(t.state, GuidanceState::InObstacle);
  const double d = 0.03, w = 0.1;
  expectVec(t.force, Vec3(g.k_g, -g.k_c * 0.08 - g.k_r * (d + d * d * d / (w * w)), 0), 1e-9);
}

TEST_F(ChannelFsm, BehindTheLocalPathIsOutOfBounds) {
  fsm.tick(Vec3(0.15, 0.05, 0), Vec3::Zero());           // acquire cell 1: path from x = 0.1 to 0.3
  auto t = fsm.tick(Vec3(0.07, 0.05, 0), Vec3::Zero());  // back into cell 0, 0.03 behind P_l
  EXPECT_EQ(t.state, GuidanceState::OutOfBounds);
  // F_g + F_c (to P_l) + F_r pushing forward by k_r·0.03.
  expectVec(t.force, Vec3(g.k_g + g.k_c * 0.03 + g.k_r * 0.03, 0, 0), 1e-9);
}

TEST_F(ChannelFsm, OutOfTheModelIsPushedBackIn) {
  fsm.tick(Vec3(0.05, 0.05, 0), Vec3::Zero());
  auto t = fsm.tick(Vec3(-0.02, 0.05, 0), Vec3::Zero());
  EXPECT_EQ(t.state, GuidanceState::OutOfModel);
  expectVec(t.force, Vec3(g.k_r * 0.02, 0, 0), 1e-9);
}

TEST_F(ChannelFsm, AJumpFarAwayReacquiresTheLocalChannel) {
  fsm.tick(Vec3(0.05, 0.05, 0), Vec3::Zero());
  auto t = fsm.tick(Vec3(0.25, 0.25, 0), Vec3::Zero());  // cell (2,2): not adjacent to cell 0
  EXPECT_EQ(t.state, GuidanceState::Tracking);
  EXPECT_EQ(fsm.currentCell(), 10);
  EXPECT_EQ(fsm.previousCell(), -1);
  EXPECT_EQ(fsm.nextCell(), 6);  // (2,1) and (3,2) both have U = 2: ties go to the lower id
}

TEST_F(ChannelFsm, AtTheGoalSnapsToTheGoalVertex) {
  fsm.tick(Vec3(0.25, 0.05, 0), Vec3::Zero());
  auto t = fsm.tick(Vec3(0.33, 0.06, 0), Vec3::Zero());  // enters the goal cell
  EXPECT_EQ(t.state, GuidanceState::AtGoal);
  expectVec(t.force, g.k_t * Vec3(0.04, -0.01, 0), 1e-9);
}

TEST_F(ChannelFsm, StartingInsideAnObstacleGivesNoGuidanceUntilFree) {
  auto t = fsm.tick(Vec3(0.15, 0.15, 0), Vec3(0.1, 0, 0));
  EXPECT_EQ(t.state, GuidanceState::InObstacle);
  EXPECT_EQ(t.cell, -1);
  t = fsm.tick(Vec3(0.05, 0.15, 0), Vec3::Zero());
  EXPECT_EQ(t.state, GuidanceState::Tracking);
  EXPECT_EQ(fsm.currentCell(), 4);
}

TEST(Renderer, SwitchingMethodsRampsInsteadOfStepping) {
  DeviceCapabilities caps;
  caps.max_force_rate = 1e6;  // let the ramp, not the rate limit, shape the output
  GuidanceGains g;
  GuidanceRenderer r;
  r.configure(caps, g, 0.1);
  PathGuidance a, b;
  a.install({Vec3(0, 0, 0), Vec3(1, 0, 0)}, g);
  b.install({Vec3(0, 0, 0), Vec3(0, 1, 0)}, g);
  r.select(&a);
  Vec3 f = Vec3::Zero();
  for (int i = 0; i < 200; ++i) f = r.render(Vec3(0.5, 0, 0), Vec3::Zero(), 1e-3);
  EXPECT_NEAR(f.x(), g.k_dir, 1e-9);  // engaged
  r.select(&b);
  const Vec3 first = r.render(Vec3(0, 0.5, 0), Vec3::Zero(), 1e-3);  // b alone would give k_dir along y
  EXPECT_NEAR(r.lastTick().force.y(), g.k_dir, 1e-9);
  EXPECT_LT(first.norm(), 0.01 * caps.max_force) << "a method change must not step the force";
  EXPECT_TRUE(r.lastFlags() & kFilterRamping);
  for (int i = 0; i < 200; ++i) f = r.render(Vec3(0, 0.5, 0), Vec3::Zero(), 1e-3);
  EXPECT_NEAR(f.y(), g.k_dir, 1e-9);
  GuidanceGains tooStiff = g;
  tooStiff.k_c = 1e6;
  EXPECT_THROW(r.configure(caps, tooStiff, 0.1), std::invalid_argument);
}

TEST_F(ChannelFsm, APortalPathStartsAtTheUserAndUsesTheFaceUpToSidesThatBorderOnlyFreeCells) {
  // Cells (2,0) → (3,0): their face x = 0.3, y in [0, 0.1]. Above it (2,1) and (3,1) are wholly
  // free; below it is the model's edge. Aimed from high in (2,0) to high beyond, the crossing may
  // rise above the face's middle half (y 0.075) towards the free side, never towards the edge.
  // The windows' probes search only beside a known cell: bounded, where locate() may scan all.
  EXPECT_EQ(m.locateNear(Vec3(0.15, 0.05, 0), 0), 1);
  EXPECT_EQ(m.locateNear(Vec3(0.35, 0.05, 0), 0), -1);  // two cells on
  EXPECT_EQ(m.locate(Vec3(0.35, 0.05, 0), 0), 3);
  const Vec3 start(0.22, 0.098, 0);
  Cell beyond = m.cells[3];
  beyond.centre = Vec3(0.45, 0.095, 0);  // a cell past the model's bounds: the path aims high
  const LocalPath without = portalPath(nullptr, m.cells[2], m.cells[3], &beyond, 2, nullptr, {&start, nullptr, {}});
  const LocalPath with = portalPath(nullptr, m.cells[2], m.cells[3], &beyond, 2, nullptr,
                                    {&start, &m, {2, 2, 3, -1, -1}});
  for (const LocalPath* p : {&without, &with}) {
    ASSERT_GE(p->count, 2);
    EXPECT_EQ(p->points[0], start);  // from where the user is
  }
  const auto crossing = [](const LocalPath& p) {
    for (int k = 0; k + 1 < p.count; ++k) {
      const Vec3 &a = p.points[std::size_t(k)], &b = p.points[std::size_t(k) + 1];
      if ((a.x() - 0.3) * (b.x() - 0.3) <= 0 && a.x() != b.x())
        return a.y() + (0.3 - a.x()) / (b.x() - a.x()) * (b.y() - a.y());
    }
    return -1.0;
  };
  EXPECT_LE(crossing(without), 0.075 + 1e-9);  // no model: the middle half
  EXPECT_GT(crossing(with), 0.09);             // the free side: up to its edge
  // Beside the obstacle cell (1,1) the face of (0,0) and (1,0) keeps its margin on that side.
  const Vec3 low(0.02, 0.098, 0);
  const LocalPath nearWall = portalPath(nullptr, m.cells[0], m.cells[1], &m.cells[2], 2, nullptr,
                                        {&low, &m, {0, 0, 1, 2, -1}});
  for (int k = 0; k + 1 < nearWall.count; ++k) {
    const Vec3 &a = nearWall.points[std::size_t(k)], &b = nearWall.points[std::size_t(k) + 1];
    if ((a.x() - 0.1) * (b.x() - 0.1) <= 0 && a.x() != b.x()) {
      EXPECT_LE(a.y() + (0.1 - a.x()) / (b.x() - a.x()) * (b.y() - a.y()), 0.075 + 1e-9);
    }
  }
}

TEST_F(ChannelFsm, OnPortalPathsAWhollyFreeCellLetsTheHandStrayAQuarterWidthBeforeFcPulls) {
  GuidanceGains portal = g;
  portal.paper_local_paths = false;
  ChannelGuidance f;
  f.install(&m, portal);
  // Cell 0 (0.1 wide, wholly free): its path runs along y = 0.05 towards cell 1.
  auto t = f.tick(Vec3(0.05, 0.05, 0), Vec3::Zero());
  ASSERT_EQ(t.state, GuidanceState::Tracking);
  t = f.tick(Vec3(0.06, 0.07, 0), Vec3::Zero());  // 0.02 off the path: inside the band of 0.025
  EXPECT_NEAR(t.force.y(), 0.0, 1e-9) << t.force.transpose();
  t = f.tick(Vec3(0.07, 0.09, 0), Vec3::Zero());  // 0.04 off: pulled back by k_c·(0.04 - 0.025)
  EXPECT_LT(t.force.y(), 0.0);
  EXPECT_NEAR(t.force.y(), -portal.k_c * (0.04 - 0.025), 0.02 * portal.k_c * 0.015) << t.force.transpose();
  // A cell that holds a wall is followed exactly: eq. 23's pull from the first millimetre.
  m.cells[0].transparency = 0.9;
  ChannelGuidance tight;
  tight.install(&m, portal);
  tight.tick(Vec3(0.05, 0.05, 0), Vec3::Zero());
  t = tight.tick(Vec3(0.06, 0.07, 0), Vec3::Zero());
  EXPECT_LT(t.force.y(), -0.5 * portal.k_c * 0.02) << t.force.transpose();
}

// F_g fades between v_g and 2·v_g of speed along the local path: the pull does not carry the hand
// into a turn faster than a person moves. Backwards, or slow, it is the paper's k_g.
TEST_F(ChannelFsm, TheGoalForceFadesAboveTheSpeedAPersonMoves) {
  auto goalForce = [&](double along) {
    ChannelGuidance f;
    f.install(&m, g);
    return f.tick(Vec3(0.05, 0.05, 0), Vec3(along, 0, 0)).parts.goal.x();
  };
  EXPECT_NEAR(goalForce(0), g.k_g, 1e-12);
  EXPECT_NEAR(goalForce(-3 * g.v_g), g.k_g, 1e-12);
  EXPECT_NEAR(goalForce(g.v_g), g.k_g, 1e-12);
  EXPECT_NEAR(goalForce(1.5 * g.v_g), 0.5 * g.k_g, 1e-12);
  EXPECT_NEAR(goalForce(2 * g.v_g), 0.0, 1e-12);
  EXPECT_NEAR(goalForce(10 * g.v_g), 0.0, 1e-12);
  // The speed is the gains' as the hand feels them: in scene units it scales as lengths do.
  const auto m2 = WorkspaceMapping::fit(Vec3(0, 0, 0), Vec3(1, 1, 0), 2, DeviceCapabilities{});
  EXPECT_NEAR(gainsInScene(g, m2).v_g, g.v_g * m2.scale, 1e-12);
  EXPECT_NEAR(feltGains(gainsInScene(g, m2), m2).v_g, g.v_g, 1e-12);
  GuidanceGains bad = g;
  bad.v_g = 0;
  EXPECT_THROW(checkGains(bad, DeviceCapabilities{}), std::invalid_argument);
}
