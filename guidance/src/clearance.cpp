#include "ariadne/guidance/clearance.h"

#include "ariadne/guidance/heading.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ariadne::guidance {
namespace {
constexpr double kOneSided = 0.9;    // clearance slope above which one obstacle is nearest
constexpr double kLineMargin = 0.1;  // reaches off a line beyond which the hand is let come to it
}  // namespace

void ClearanceField::build(CollisionChecker& checker, double reach, double step, std::size_t max_nodes,
                           double max_step) {
  if (!(reach > 0) || !std::isfinite(reach)) throw std::invalid_argument("clearance field: reach must be > 0");
  if (!(step > 0) || !std::isfinite(step)) throw std::invalid_argument("clearance field: step must be > 0");
  static std::atomic<std::uint64_t> builds{0};
  serial_ = ++builds;
  const Scene& s = checker.scene();
  dim_ = s.dim;
  lo_ = s.lo;
  period_ = s.topology() == Space::SE2 ? 2 * kPi * s.heading_scale : 0.0;
  hi_ = s.hi;
  reach_ = reach;
  for (;;) {  // the finest step within the node budget
    std::size_t count = 1;
    for (int a = 0; a < 3; ++a) {
      n_[a] = a < dim_ ? std::max(2, int(std::ceil((hi_[a] - lo_[a]) / step - 1e-9)) + 1) : 1;
      count *= std::size_t(n_[a]);
    }
    // Beyond the budget for max_step's sake, but eight budgets at most: memory stays bounded.
    if (count <= max_nodes || (step * 1.25 > max_step && count <= 8 * max_nodes)) break;
    step *= 1.25;
  }
  step_ = step;
  values_.assign(std::size_t(n_[0]) * std::size_t(n_[1]) * std::size_t(n_[2]), 0.f);
  dirs_.assign(values_.size() * std::size_t(dim_), 0.f);
  auto point = [&](int x, int y, int z) {
    Vec3 q = lo_;
    const int c[3] = {x, y, z};
    for (int a = 0; a < dim_; ++a) q[a] = std::min(hi_[a], lo_[a] + c[a] * step_);
    return q;
  };
  // Only clearances up to the reach plus two grid diagonals matter (the removal ends one
  // diagonal beyond the reach; the second keeps the interpolation there exact): the cheap
  // certificate query settles the rest, a sample in an obstacle is 0 (no direction out of it is
  // needed), and only the band near a surface asks for an exact distance.
  const double cap = reach_ + 2 * slack();
  for (int z = 0; z < n_[2]; ++z)
    for (int y = 0; y < n_[1]; ++y)
      for (int x = 0; x < n_[0]; ++x) {
        const Vec3 q = point(x, y, z);
        const auto near = checker.proximity(q, cap);
        const std::size_t i = index(x, y, z);
        values_[i] = near == CollisionChecker::Proximity::Clear       ? float(cap)
                     : near == CollisionChecker::Proximity::Colliding ? 0.f
                                                                      : float(checker.clearance(q));
      }
  // Then each band sample's nearest-obstacle direction (the values of its neighbours first) and,
  // in a 3-D translation space, its parts' planes (in index order: plane_first_ grows with i).
  const bool parts = dim_ == 3 && period_ == 0;
  plane_first_.clear();
  planes_.clear();
  if (parts) plane_first_.assign(values_.size() + 1, 0);
  for (int z = 0; z < n_[2]; ++z)
    for (int y = 0; y < n_[1]; ++y)
      for (int x = 0; x < n_[0]; ++x) {
        const std::size_t i = index(x, y, z);
        if (parts) plane_first_[i] = std::uint32_t(planes_.size());
        if (!(values_[i] > 0 && values_[i] < float(cap))) continue;
        nearestDirection(checker, point(x, y, z), x, y, z, float(cap));
        if (parts) partPlanes(checker, point(x, y, z), float(cap));
      }
  if (parts) plane_first_.back() = std::uint32_t(planes_.size());
}

void ClearanceField::partPlanes(CollisionChecker& checker, const Vec3& q, float cap) {
  CollisionChecker::PartDistance near[kPartsPerSample];
  const std::size_t n = checker.nearParts(q, cap, near, kPartsPerSample);
  for (std::size_t k = 0; k < n; ++k) {
    if (!near[k].convex) continue;  // its planes may lie above its distance: the blend reads it
    const Vec3& d = near[k].away;
    planes_.push_back({near[k].pair, float(near[k].distance), {float(d.x()), float(d.y()), float(d.z())}});
  }
}

// Real-time safe: fixed arrays, no allocation.
double ClearanceField::partBound(const std::size_t* idx, const Vec3* corner, int corners, const Vec3& qIn, Vec3& away,
                                 double& opposite) const noexcept {
  struct Bound {
    std::uint32_t pair;
    double value;
    Vec3 away;
  };
  Bound b[8 * kPartsPerSample];
  int count = 0;
  for (int k = 0; k < corners; ++k)
    for (std::uint32_t j = plane_first_[idx[k]]; j < plane_first_[idx[k] + 1]; ++j) {
      const PartPlane& p = planes_[j];
      const Vec3 d(p.away[0], p.away[1], p.away[2]);
      const double v = p.distance + d.dot(qIn - corner[k]);
      int m = 0;
      while (m < count && b[m].pair != p.pair) ++m;
      if (m == count) b[count++] = {p.pair, v, d};
      else if (v > b[m].value) b[m] = {p.pair, v, d};
    }
  int arg = -1;
  for (int m = 0; m < count; ++m)
    if (arg < 0 || b[m].value < b[arg].value) arg = m;
  opposite = std::numeric_limits<double>::infinity();
  if (arg < 0) return opposite;
  away = b[arg].away;
  for (int m = 0; m < count; ++m)
    if (m != arg && b[m].away.dot(away) < -0.5) opposite = std::min(opposite, std::max(0.0, b[m].value));
  return b[arg].value;
}

// The direction away from the obstacle nearest to sample (x, y, z) at q. From the neighbouring
// samples' differences where they show one obstacle (a slope of 1 within 10 %: most of the band,
// at no cost), else by central differences of the exact clearance an eighth of a step either
// side (one-sided where a side touches: forward differences alone read FCL's distance error, up
// to a tenth of a millimetre for a cylinder, as a slope). Left 0 near a medial line, where no
// one obstacle is nearest.
void ClearanceField::nearestDirection(CollisionChecker& checker, const Vec3& q, int x, int y, int z, float cap) {
  const std::size_t i = index(x, y, z);
  const double c = values_[i];
  const int at[3] = {x, y, z};
  auto inBand = [&](int a, int d, double& v) {
    int k[3] = {at[0], at[1], at[2]};
    k[a] += d;
    if (k[a] < 0 || k[a] >= n_[a]) return false;
    v = values_[index(k[0], k[1], k[2])];
    return v > 0 && v < cap;
  };
  Vec3 g = Vec3::Zero();
  bool sampled = true;
  for (int a = 0; a < dim_ && sampled; ++a) {
    double up = 0, down = 0;
    const bool u = inBand(a, 1, up), d = inBand(a, -1, down);
    if (u && d) g[a] = (up - down) / (2 * step_);
    else if (u) g[a] = (up - c) / step_;
    else if (d) g[a] = (c - down) / step_;
    else sampled = false;
  }
  if (!sampled || std::fabs(g.norm() - 1) > 0.1) {
    const double h = step_ / 8;
    for (int a = 0; a < dim_; ++a) {
      Vec3 e = Vec3::Zero();
      e[a] = h;
      const double up = checker.clearance(q + e), down = checker.clearance(q - e);
      g[a] = up > 0 && down > 0 ? (up - down) / (2 * h) : up > 0 ? (up - c) / h : (c - down) / h;
    }
  }
  const double len = g.norm();
  if (!(len > 0.5) || !std::isfinite(len)) return;
  for (int a = 0; a < dim_; ++a) dirs_[i * std::size_t(dim_) + std::size_t(a)] = float(g[a] / len);
}

// Real-time safe.
ClearanceField::Nearest ClearanceField::nearest(const Vec3& qAny) const noexcept {
  Nearest n;
  if (values_.empty() || !qAny.allFinite()) return n;
  const Vec3 qIn = headingInto(qAny, lo_.z(), period_);  // SE2: the turn as the field holds it
  int i[3] = {0, 0, 0};
  double t[3] = {0, 0, 0};
  for (int a = 0; a < dim_; ++a) {
    const double u = std::clamp((qIn[a] - lo_[a]) / step_, 0.0, double(n_[a] - 1));
    i[a] = std::min(int(u), n_[a] - 2);
    t[a] = u - i[a];
  }
  // The multilinear blend, and each corner's first-order prediction from its own nearest
  // obstacle: c_k + n_k·(q − x_k) is exact beside a flat wall (and below the truth beside a
  // convex one), so the least of them is the clearance even in a passage only a few samples
  // wide, where the blend of a tent's samples reads low and its slope points anywhere.
  double c = 0;
  Vec3 g = Vec3::Zero();
  double best = std::numeric_limits<double>::infinity();
  int arg = -1;
  Vec3 dir[8], at[8];
  double pred[8];
  std::size_t at_index[8];
  const int corners = dim_ == 3 ? 8 : 4;
  for (int k = 0; k < corners; ++k) {
    const int b[3] = {k & 1, (k >> 1) & 1, (k >> 2) & 1};
    double w = 1;
    double dw[3] = {1, 1, 1};
    for (int a = 0; a < dim_; ++a) {
      const double wa = b[a] ? t[a] : 1 - t[a];
      for (int e = 0; e < dim_; ++e) dw[e] *= (e == a) ? (b[a] ? 1.0 : -1.0) : wa;
      w *= wa;
    }
    const std::size_t idx = index(i[0] + b[0], i[1] + b[1], dim_ == 3 ? i[2] + b[2] : 0);
    const double v = values_[idx];
    at_index[k] = idx;
    at[k] = lo_;
    for (int a = 0; a < dim_; ++a) at[k][a] = lo_[a] + (i[a] + b[a]) * step_;
    c += w * v;
    for (int a = 0; a < dim_; ++a) g[a] += dw[a] * v / step_;
    // The corner's plane: c_k + n_k·(q − x_k), or +infinity where it has no direction.
    dir[k].setZero();
    pred[k] = std::numeric_limits<double>::infinity();
    for (int a = 0; a < dim_; ++a) dir[k][a] = dirs_[idx * std::size_t(dim_) + std::size_t(a)];
    if (dir[k].isZero()) continue;
    pred[k] = v + dir[k].dot(qIn - at[k]);
  }
  // A corner's plane applies where it is not far below the blend: across a thin wall's end a
  // sample's nearest face is the wall's other side, and its plane reads 0 or less here.
  const double floor = c - slack();
  for (int k = 0; k < corners; ++k) {
    if (pred[k] < best && pred[k] >= floor) {
      best = pred[k];
      arg = k;
    }
  }
  if (dim_ == 2) g.z() = 0;
  n.slope = g.allFinite() ? std::min(1.0, g.norm()) : 0.0;
  // Where one obstacle is clearly nearest the blend is true to a grid diagonal and its slope
  // turns smoothly round a convex corner, where each sample's own plane would not; elsewhere (a
  // passage a few samples wide, a medial line) the planes are what is true.
  if (arg < 0 || n.slope > kOneSided) {
    n.clearance = c;
    if (n.slope > 1e-6) n.away = g / g.norm();
  } else {
    n.clearance = std::max(0.0, best);
    n.away = dir[arg];
  }
  // The parts' bound is never above the truth beside convex parts: where it reads nearer, it is
  // the clearance, its part the nearest and its other parts the opposite side.
  if (!plane_first_.empty()) {
    Vec3 away = Vec3::Zero();
    double opposite = 0;
    const double bound = partBound(at_index, at, corners, qIn, away, opposite);
    if (bound < n.clearance) {
      n.clearance = std::max(0.0, bound);
      n.away = away;
      n.opposite = opposite;
      return n;
    }
  }
  if (arg < 0) return n;
  // The nearest obstacle on the other side, as a passage narrower than the reach has: among the
  // corners, and the row of samples beyond them away from the nearest wall (between the wall and
  // a passage's first row of samples, the corners see only that wall).
  auto consider = [&](double p, const Vec3& d) {
    if (p < n.opposite && p >= floor && d.dot(n.away) < -0.5) n.opposite = std::max(0.0, p);
  };
  for (int k = 0; k < corners; ++k) consider(pred[k], dir[k]);
  int axis = 0;
  for (int a = 1; a < dim_; ++a)
    if (std::fabs(n.away[a]) > std::fabs(n.away[axis])) axis = a;
  const int row = n.away[axis] > 0 ? i[axis] + 2 : i[axis] - 1;
  if (row >= 0 && row < n_[axis])
    for (int k = 0; k < corners; ++k) {
      const int b[3] = {k & 1, (k >> 1) & 1, (k >> 2) & 1};
      if (b[axis]) continue;  // each sample of the row once
      int c3[3] = {i[0] + b[0], i[1] + b[1], dim_ == 3 ? i[2] + b[2] : 0};
      c3[axis] = row;
      const std::size_t idx = index(c3[0], c3[1], c3[2]);
      Vec3 d = Vec3::Zero(), x = lo_;
      for (int a = 0; a < dim_; ++a) {
        d[a] = dirs_[idx * std::size_t(dim_) + std::size_t(a)];
        x[a] = lo_[a] + c3[a] * step_;
      }
      if (!d.isZero()) consider(values_[idx] + d.dot(qIn - x), d);
    }
  return n;
}

double ClearanceField::at(const Vec3& q, Vec3* gradient) const noexcept {
  const Nearest n = nearest(q);
  if (gradient) *gradient = n.away * n.slope;
  return n.clearance;
}

ClearanceField guidanceClearance(CollisionChecker& checker, double reach_radii, double min_reach) {
  const Scene& s = checker.scene();
  const double radius = checker.robotRadius(s.dim);
  // Half the planner's finest cell, and in 2-D no coarser (beyond the node budget if need be):
  // a passage the planner finds passable holds a free cell of that size, so two rows of samples
  // lie inside it, one nearest to each of its walls. In R3 and SE3 the budget rules: 2^21
  // samples, a 7.8 mm step in a metre (about 20 MB and, on hole3d's mesh, a second of queries
  // more than 2^18, whose 18 mm step left passages 15-20 mm wider than the robot without a
  // sample inside: guided hands met their walls in a quarter of the trials or more); a passage
  // narrower than two steps is read by the blend and the parts' planes. SE2 keeps 2^18: its
  // world thread rebuilds the field for every cut of the heading as the bar turns.
  const bool translation3 = s.dim == 3 && s.topology() != Space::SE2;
  const double finest = s.finestCell();
  const double reach = std::max(reach_radii * radius, min_reach);  // guidanceReach's, with min_reach
  ClearanceField f;
  f.build(checker, reach, 0.5 * std::min({radius, reach, finest}),
          translation3 ? std::size_t(1) << 21
          : s.dim == 3 ? std::size_t(1) << 18
                       : std::size_t(1) << 20,
          s.dim == 3 ? std::numeric_limits<double>::infinity() : 0.5 * finest);
  return f;
}

ClearanceField guidanceClearance(CollisionChecker& checker, double reach_radii, const WorkspaceMapping& mapping) {
  return guidanceClearance(checker, reach_radii, kMinWallReachFelt * mapping.scale);
}

double guidanceReach(double robot_radius, double reach_radii, const WorkspaceMapping& mapping) noexcept {
  return std::max(reach_radii * robot_radius, kMinWallReachFelt * mapping.scale);
}

// Real-time safe.
Vec3 restPoint(const ClearanceField& field, const Vec3& p, double cap) noexcept {
  if (field.empty() || !p.allFinite()) return p;
  const ClearanceField::Nearest n = field.nearest(p);
  const double r = field.reach();
  if (!(n.clearance < r) || n.away.isZero()) return p;
  const double rest = std::min(r, 0.5 * (n.clearance + n.opposite));
  return p + std::clamp(rest - n.clearance, 0.0, cap) * n.away;
}

// Real-time safe.
Vec3 keepClearance(const ClearanceField& field, const Vec3& q, const Vec3& f, double k_w, const Vec3& aim,
                   const Vec3& v, double tau, bool aim_on_line) noexcept {
  if (field.empty()) return f;
  const ClearanceField::Nearest n = field.nearest(q);
  const double r = field.reach();
  // The clearance tau ahead: a hand closing on the wall at v_in meets it as if that much nearer
  // (nothing is added for one that keeps its distance or draws away), by no more than the two
  // grid diagonals beyond the reach where the field is still exact.
  const double approach = v.allFinite() && tau > 0 ? std::max(0.0, -v.dot(n.away)) : 0.0;
  const double c = n.clearance - std::min(tau * approach, 2 * field.slack());
  // Between the samples the field may read up to a grid diagonal high: the removal starts
  // that much beyond the reach, so that no point truly within it escapes. It stops at the
  // clearance of a point the method must bring the hand to (a ball's centre): that point is
  // free, and to hold the hand off it would stall the guidance.
  const double aimed = aim.allFinite() ? field.at(aim) : std::numeric_limits<double>::infinity();
  // A line's nearest point: the hand must come nearer the walls to reach the line only where it
  // is off the line, and farther off the walls than that point.
  const bool let_be = aim_on_line ? c > aimed && (q - aim).norm() > kLineMargin * r : !(c < aimed);
  if (!(c < r + field.slack()) || let_be || n.away.isZero()) return f;
  Vec3 out = f;
  // Beside one obstacle the force may not push into it. Between two (the middle of a passage
  // narrower than the reach, its mouth: the blend's slope falls) no direction is "into" the
  // wall: the way on leads between them.
  const double into = -out.dot(n.away);
  if (into > 0 && n.slope > kOneSided) out += into * n.away;
  // The wall penalty, less the other side's where a passage is narrower than twice the reach:
  // k_w·(opposite − c) there, a spring about the passage's middle with no step where the nearest
  // wall changes sides, and never a push towards the nearer wall.
  if (c < r) out += k_w * (std::min(r, std::max(c, n.opposite)) - c) * n.away;
  return out;
}

}  // namespace ariadne::guidance
