#pragma once
// Local paths of the Kautham paper, section IV: the segment τ_l between the current cell c_c and
// the next cell c_n (eqs 7–11), and the join of the previous segment τ_lo to the current one τ_lc
// with auxiliary segments (eqs 12–17). Fixed-size, allocation-free, noexcept.
#include <array>
#include <cstdint>

#include "ariadne/common/cell.h"
#include "ariadne/guidance/cell_model.h"
#include "ariadne/guidance/method.h"

namespace ariadne::guidance {

struct LocalSegment {
  Vec3 p_s = Vec3::Zero();   // centre of the smaller cell c_s (eq. 7); the segment passes through it
  Vec3 v_m = Vec3::UnitX();  // movement axis (eq. 9): ±x, ±y or ±z
  Vec3 P_l = Vec3::Zero();   // lower bound (eq. 10)
  Vec3 P_h = Vec3::Zero();   // upper bound (eq. 11)
  double w_c = 0, w_n = 0;   // sizes of c_c and c_n along v_m
};

// Eqs 7–11 for a pair of neighbouring cells. Sizes are taken along the movement axis, which is
// the paper's scalar w for cubic cells.
LocalSegment localSegment(const Cell& current, const Cell& next, int dim) noexcept;

// The cases of section IV-B.
enum class JoinKind : std::uint8_t {
  First,                     // no previous segment
  CollinearParallel,         // eq. 16: same line
  CoplanarParallel,          // parallel lines offset along one axis: one auxiliary segment
  NonCoincidentParallel,     // offset along two axes: two auxiliary segments
  CoplanarPerpendicular,     // the lines meet: a corner
  NonCoplanarPerpendicular,  // skew lines: one auxiliary segment along the third axis
  Portal,                    // through the middles of the faces the cells share (portalPath)
};
const char* toString(JoinKind k) noexcept;

// The polyline the user is held on while in c_c: from the previous segment's lower bound, along
// τ_lo to a point inside c_c, through the auxiliary segments, along τ_lc to its upper bound.
struct LocalPath {
  std::array<Vec3, 6> points{};
  int count = 0;
  JoinKind kind = JoinKind::First;
};

LocalPath firstPath(const LocalSegment& current) noexcept;
LocalPath joinPath(const LocalSegment& previous, const LocalSegment& current, const Cell& currentCell) noexcept;

// The middle of the face two neighbouring cells share.
Vec3 faceMiddle(const Cell& a, const Cell& b, int dim) noexcept;
// What a portal path may know beyond its cells: where the user is (the path then starts there,
// inside the current cell, instead of at the previous cell's centre), and the model the cells
// come from with their indices in it, in portalPath's order (previous, current, next, after,
// beyond; -1 for none): a face's side that borders only wholly free cells then needs no margin.
struct PortalContext {
  const Vec3* start = nullptr;
  const CellModel* model = nullptr;
  std::array<std::int32_t, 5> ids{-1, -1, -1, -1, -1};
};

// The local path through the faces the cells of the local channel share: from the previous
// cell's centre (or the current cell's without one, or the user's position given in context)
// across each shared face on to the face after the last cell given (after, or beyond it), or to
// the centre of the channel's last cell. Each face is crossed where the way between its
// neighbours crosses it (at the face's middle where that way does not), keeping a quarter of the
// face clear on each side that may border an obstacle, so a staircase of cells is crossed nearly
// straight; each piece lies inside one cell of the channel, so the path keeps the clearance the
// cells have. Real-time safe.
LocalPath portalPath(const Cell* previous, const Cell& current, const Cell& next, const Cell* after, int dim,
                     const Cell* beyond = nullptr, const PortalContext& context = {}) noexcept;

// Nearest point of the polyline to q, the unit direction of the piece it lies on, and where q
// projects on the first piece (L < 0: behind the start).
struct PathProjection {
  Vec3 closest = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();
  double L_first = 0;
  int piece = 0;
};
PathProjection project(const LocalPath& path, const Vec3& q) noexcept;

}  // namespace ariadne::guidance
