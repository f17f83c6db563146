// Real-time safe: every function here is noexcept and allocation-free.
#include "ariadne/guidance/local_path.h"

#include <cmath>

#include "ariadne/guidance/primitives.h"

namespace ariadne::guidance {
namespace {

int dominantAxis(const Vec3& v, int dim) noexcept {
  int a = 0;
  for (int k = 1; k < dim; ++k)
    if (std::fabs(v[k]) > std::fabs(v[a])) a = k;
  return a;
}

constexpr double kEps = 1e-12;

}  // namespace

const char* toString(JoinKind k) noexcept {
  switch (k) {
    case JoinKind::First: return "first";
    case JoinKind::CollinearParallel: return "collinear-parallel";
    case JoinKind::CoplanarParallel: return "coplanar-parallel";
    case JoinKind::NonCoincidentParallel: return "non-coincident-parallel";
    case JoinKind::CoplanarPerpendicular: return "coplanar-perpendicular";
    case JoinKind::NonCoplanarPerpendicular: return "non-coplanar-perpendicular";
    case JoinKind::Portal: return "portal";
  }
  return "?";
}

LocalSegment localSegment(const Cell& cc, const Cell& cn, int dim) noexcept {
  LocalSegment s;
  const Vec3 v_d = cn.centre - cc.centre;  // eq. 8
  const int a = dominantAxis(v_d, dim);    // eq. 9 (its |v_dy|/|v_dy| typo read as v_dy/|v_dy|)
  s.v_m = Vec3::Zero();
  s.v_m[a] = v_d[a] >= 0 ? 1.0 : -1.0;
  s.w_c = cc.size[a];
  s.w_n = cn.size[a];
  const bool currentIsSmaller = !(s.w_n < s.w_c);  // eq. 7
  s.p_s = currentIsSmaller ? cc.centre : cn.centre;
  if (currentIsSmaller) {  // eqs 10, 11, first cases
    s.P_l = cc.centre - 0.5 * s.w_c * s.v_m;
    s.P_h = cc.centre + 0.5 * (s.w_c + s.w_n) * s.v_m;
  } else {  // second cases
    s.P_l = s.p_s - (s.w_c + 0.5 * s.w_n) * s.v_m;
    s.P_h = s.p_s;
  }
  return s;
}

LocalPath firstPath(const LocalSegment& cur) noexcept {
  LocalPath p;
  p.points[0] = cur.P_l;
  p.points[1] = cur.P_h;
  p.count = 2;
  p.kind = JoinKind::First;
  return p;
}

LocalPath joinPath(const LocalSegment& prev, const LocalSegment& cur, const Cell& cc) noexcept {
  LocalPath p;
  p.points[0] = prev.P_l;
  const Vec3 u = prev.v_m, w = cur.v_m;
  const Vec3 d = cur.p_s - prev.p_s;  // eq. 14: v_au
  int n = 1;
  if (std::fabs(std::fabs(u.dot(w)) - 1.0) < kEps) {  // eq. 13: parallel
    const Vec3 off = d - d.dot(w) * w;                // what separates the two lines
    // τ_lo is enlarged to the point level with c_c's centre, inside c_c.
    const Vec3 t1 = prev.p_s + (cc.centre - prev.p_s).dot(u) * u;
    int axes = 0;
    for (int a = 0; a < 3; ++a) axes += std::fabs(off[a]) > kEps;
    if (axes == 0) {
      p.kind = JoinKind::CollinearParallel;  // eq. 16
    } else {
      p.points[n++] = t1;
      Vec3 at = t1;
      for (int a = 0; a < 3; ++a) {  // one auxiliary segment per offset axis
        if (std::fabs(off[a]) <= kEps) continue;
        at[a] += off[a];
        p.points[n++] = at;
      }
      p.kind = axes == 1 ? JoinKind::CoplanarParallel : JoinKind::NonCoincidentParallel;
    }
  } else {                                        // eq. 12: perpendicular
    const Vec3 corner = prev.p_s + d.dot(u) * u;  // on τ_lo, level with τ_lc
    const Vec3 third = u.cross(w);
    const double skew = d.dot(third);
    p.points[n++] = corner;
    if (std::fabs(skew) <= kEps) {
      p.kind = JoinKind::CoplanarPerpendicular;
    } else {
      p.points[n++] = corner + skew * third;  // the auxiliary segment
      p.kind = JoinKind::NonCoplanarPerpendicular;
    }
  }
  p.points[n++] = cur.P_h;
  p.count = n;
  return p;
}

Vec3 faceMiddle(const Cell& a, const Cell& b, int dim) noexcept {
  Vec3 m = 0.5 * (a.centre + b.centre);
  for (int k = 0; k < dim; ++k) {
    const double lo = std::max(a.centre[k] - 0.5 * a.size[k], b.centre[k] - 0.5 * b.size[k]);
    const double hi = std::min(a.centre[k] + 0.5 * a.size[k], b.centre[k] + 0.5 * b.size[k]);
    m[k] = 0.5 * (lo + hi);  // the shared plane along the touching axis, the overlap's middle along the others
  }
  return m;
}

namespace {

// The window of the face cells c1 and c2 share that a crossing may use: the face less a quarter
// of its extent on each side that may border an obstacle, along every axis but the touching one
// (axis), which is the shared plane. With a model, a side whose neighbouring cells just beyond
// the face's edge (probed on both sides of the plane, at the edge's ends and middle) are all
// wholly free needs no such margin, and a crossing may use the face up to that edge.
struct Window {
  int axis = -1;
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
};

// Whether the cells just beyond the low or `high` side of a face along axis k are all wholly
// free: probed next to the cell on each side of the face's plane (below it: `low`, above: `up`),
// among its neighbours only, so that the search is bounded; a cell not found counts as not free.
// Real-time safe.
bool sideFree(const CellModel& m, const Window& face, int k, bool high, std::int32_t low, std::int32_t up,
              double eps) noexcept {
  const int axis = face.axis, other = 3 - axis - k;  // 3-D: the face's remaining axis (the edge runs along it)
  for (int across = -1; across <= 1; across += 2) {
    for (int along = 0; along < (m.dim == 3 ? 3 : 1); ++along) {
      Vec3 x = face.lo;
      x[axis] = face.lo[axis] + across * eps;
      x[k] = high ? face.hi[k] + eps : face.lo[k] - eps;
      if (m.dim == 3) x[other] = face.lo[other] + eps + along * 0.5 * (face.hi[other] - face.lo[other] - 2 * eps);
      const std::int32_t c = m.locateNear(x, across < 0 ? low : up);
      if (c < 0 || m.cells[std::size_t(c)].transparency < 1.0) return false;
    }
  }
  return true;
}

Window crossingWindow(const Cell& c1, const Cell& c2, int dim, const CellModel* model, std::int32_t id1,
                      std::int32_t id2) noexcept {
  Window face;
  for (int k = 0; k < dim; ++k) {
    face.lo[k] = std::max(c1.centre[k] - 0.5 * c1.size[k], c2.centre[k] - 0.5 * c2.size[k]);
    face.hi[k] = std::min(c1.centre[k] + 0.5 * c1.size[k], c2.centre[k] + 0.5 * c2.size[k]);
    if (face.hi[k] - face.lo[k] <= kEps) face.axis = k;
  }
  for (int k = dim; k < 3; ++k) face.lo[k] = face.hi[k] = c1.centre[k];
  Window w = face;
  if (face.axis < 0) return w;
  w.hi[face.axis] = w.lo[face.axis];
  const double eps = 1e-3 * std::min(c1.width(dim), c2.width(dim));
  const bool c1Low = c1.centre[face.axis] < face.lo[face.axis];
  const std::int32_t low = c1Low ? id1 : id2, up = c1Low ? id2 : id1;
  const bool known = model && low >= 0 && up >= 0;
  for (int k = 0; k < dim; ++k) {
    if (k == face.axis) continue;
    const double inset = 0.25 * (face.hi[k] - face.lo[k]);
    if (!known || !sideFree(*model, face, k, false, low, up, eps)) w.lo[k] += inset;
    if (!known || !sideFree(*model, face, k, true, low, up, eps)) w.hi[k] -= inset;
  }
  return w;
}

// Whether the segment a→b crosses the face's plane inside its window (the segment's own cells
// then hold it: each cell is convex).
bool crossesWindow(const Vec3& a, const Vec3& b, const Window& w, int dim) noexcept {
  if (w.axis < 0 || std::fabs(b[w.axis] - a[w.axis]) <= kEps) return false;
  const double t = (w.lo[w.axis] - a[w.axis]) / (b[w.axis] - a[w.axis]);
  if (t < 0 || t > 1) return false;
  const Vec3 x = a + t * (b - a);
  for (int k = 0; k < dim; ++k)
    if (k != w.axis && (x[k] < w.lo[k] - kEps || x[k] > w.hi[k] + kEps)) return false;
  return true;
}

// Where the way from a to b crosses the window's plane, held inside the window: the shortest
// crossing for that pair of neighbours (a face middle where the way does not cross the plane).
Vec3 crossingBetween(const Window& w, const Vec3& a, const Vec3& b, const Vec3& middle) noexcept {
  if (w.axis < 0) return middle;
  const double da = a[w.axis] - w.lo[w.axis], db = b[w.axis] - w.lo[w.axis];
  if (da * db > 0 || std::fabs(da - db) <= kEps) return middle;
  const Vec3 x = a + (da / (da - db)) * (b - a);
  return x.cwiseMax(w.lo).cwiseMin(w.hi);
}

}  // namespace

LocalPath portalPath(const Cell* prev, const Cell& cur, const Cell& next, const Cell* after, int dim,
                     const Cell* beyond, const PortalContext& context) noexcept {
  // The cells in order (up to the first missing one), and the points: a start, the middle of each
  // shared face, and the last cell's centre when the channel ends there.
  constexpr int kCells = 5;
  const Cell* cells[kCells] = {prev ? prev : &cur, &cur, &next, after, after ? beyond : nullptr};
  const int first = prev && !context.start ? 0 : 1;
  int last = 2;  // the last cell present
  while (last + 1 < kCells && cells[last + 1]) ++last;
  Vec3 pts[kCells + 1];
  Window windows[kCells + 1];
  int m = 0;
  pts[m++] = context.start ? *context.start : cells[first]->centre;
  for (int k = first; k < last; ++k) {
    windows[m] = crossingWindow(*cells[k], *cells[k + 1], dim, context.model, context.ids[std::size_t(k)],
                                context.ids[std::size_t(k) + 1]);
    pts[m++] = faceMiddle(*cells[k], *cells[k + 1], dim);
  }
  if (last + 1 < kCells) pts[m++] = cells[last]->centre;  // no cell after it: the channel ends there
  // Each inner crossing moved to where the way between its neighbours crosses its face, within
  // its window: a staircase of large cells becomes nearly the straight way through them (a few
  // rounds settle it), and every crossing keeps a quarter of its face clear where a wall may be.
  for (int round = 0; round < 4; ++round)
    for (int f = 1; f + 1 < m; ++f)
      if (windows[f].axis >= 0) pts[f] = crossingBetween(windows[f], pts[f - 1], pts[f + 1], pts[f]);
  // Pulled taut: a point is dropped when the straight way past it still crosses the window of
  // every face in between, so the path is the straightest the channel holds.
  LocalPath p;
  int n = 0;
  p.points[n++] = pts[0];
  int at = 0;
  while (at < m - 1) {
    int to = at + 1;
    for (int j = m - 1; j > at + 1; --j) {
      bool ok = true;
      for (int f = at + 1; f < j && ok; ++f) ok = crossesWindow(pts[at], pts[j], windows[f], dim);
      if (ok) {
        to = j;
        break;
      }
    }
    p.points[n++] = pts[to];
    at = to;
  }
  p.count = n;
  p.kind = prev ? JoinKind::Portal : JoinKind::First;
  return p;
}

PathProjection project(const LocalPath& path, const Vec3& q) noexcept {
  PathProjection best;
  double bestD2 = INFINITY;
  for (int k = 0; k + 1 < path.count; ++k) {
    const Vec3& a = path.points[k];
    const Vec3& b = path.points[k + 1];
    if ((b - a).squaredNorm() <= kEps * kEps) continue;
    const auto pr = projectOnSegment(q, a, b);
    if (k == 0) best.L_first = pr.L;
    const double d2 = (pr.closest - q).squaredNorm();
    // Ties go to the later piece: past a corner both pieces are nearest at the corner, and only
    // the next piece's direction leads on (the earlier one would hold the user just beyond it).
    if (d2 <= bestD2 * (1 + 1e-12)) {
      bestD2 = d2;
      best.closest = pr.closest;
      best.direction = (b - a).normalized();
      best.piece = k;
    }
  }
  if (!std::isfinite(bestD2) && path.count > 0) best.closest = path.points[0];
  return best;
}

}  // namespace ariadne::guidance
