#include "ariadne/guidance/clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ariadne::guidance {
namespace {
constexpr double kOneSided = 0.9;  // clearance slope above which one obstacle is nearest
}  // namespace

void ClearanceField::build(CollisionChecker& checker, double reach, double step, std::size_t max_nodes) {
  if (!(reach > 0) || !std::isfinite(reach)) throw std::invalid_argument("clearance field: reach must be > 0");
  if (!(step > 0) || !std::isfinite(step)) throw std::invalid_argument("clearance field: step must be > 0");
  const Scene& s = checker.scene();
  dim_ = s.dim;
  lo_ = s.lo;
  hi_ = s.hi;
  reach_ = reach;
  for (;;) {  // the finest step within the node budget
    std::size_t count = 1;
    for (int a = 0; a < 3; ++a) {
      n_[a] = a < dim_ ? std::max(2, int(std::ceil((hi_[a] - lo_[a]) / step - 1e-9)) + 1) : 1;
      count *= std::size_t(n_[a]);
    }
    if (count <= max_nodes) break;
    step *= 1.25;
  }
  step_ = step;
  values_.assign(std::size_t(n_[0]) * std::size_t(n_[1]) * std::size_t(n_[2]), 0.f);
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
        values_[index(x, y, z)] = near == CollisionChecker::Proximity::Clear       ? float(cap)
                                  : near == CollisionChecker::Proximity::Colliding ? 0.f
                                                                                   : float(checker.clearance(q));
      }
}

// Real-time safe.
double ClearanceField::at(const Vec3& qIn, Vec3* gradient) const noexcept {
  if (gradient) gradient->setZero();
  if (values_.empty() || !qIn.allFinite()) return std::numeric_limits<double>::infinity();
  int i[3] = {0, 0, 0};
  double t[3] = {0, 0, 0};
  for (int a = 0; a < dim_; ++a) {
    const double u = std::clamp((qIn[a] - lo_[a]) / step_, 0.0, double(n_[a] - 1));
    i[a] = std::min(int(u), n_[a] - 2);
    t[a] = u - i[a];
  }
  double c = 0;
  Vec3 g = Vec3::Zero();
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
    const double v = values_[index(i[0] + b[0], i[1] + b[1], dim_ == 3 ? i[2] + b[2] : 0)];
    c += w * v;
    for (int a = 0; a < dim_; ++a) g[a] += dw[a] * v / step_;
  }
  if (gradient && g.allFinite()) *gradient = g;
  return c;
}

ClearanceField guidanceClearance(CollisionChecker& checker, double reach_radii, double min_reach) {
  const Scene& s = checker.scene();
  const double radius = checker.robotRadius(s.dim);
  // Half the planner's finest cell at most, so that a passage the planner finds has samples
  // inside it and its walls' directions are told apart.
  const double finest = s.finestCell();
  const double reach = std::max(reach_radii * radius, min_reach);
  ClearanceField f;
  f.build(checker, reach, 0.5 * std::min({radius, reach, finest}),
          s.dim == 3 ? std::size_t(1) << 18 : std::size_t(1) << 20);
  return f;
}

ClearanceField guidanceClearance(CollisionChecker& checker, double reach_radii, const WorkspaceMapping& mapping) {
  return guidanceClearance(checker, reach_radii, kMinWallReachFelt * mapping.scale);
}

// Real-time safe.
Vec3 keepClearance(const ClearanceField& field, const Vec3& q, const Vec3& f, double k_w, const Vec3& aim) noexcept {
  if (field.empty()) return f;
  Vec3 g;
  const double c = field.at(q, &g);
  const double r = field.reach(), slope = g.norm();
  // Between the samples the field may read up to a grid diagonal high: the removal starts
  // that much beyond the reach, so that no point truly within it escapes. It stops at the
  // clearance of a point the method must bring the hand to (a ball's centre): that point is
  // free, and to hold the hand off it would stall the guidance.
  const double aimed = aim.allFinite() ? field.at(aim) : std::numeric_limits<double>::infinity();
  if (!(c < std::min(r + field.slack(), aimed)) || !(slope > 1e-6)) return f;
  const Vec3 away = g / slope;
  Vec3 out = f;
  // Beside one obstacle the slope is 1. Between two (a passage narrower than the reach, its
  // mouth) it falls towards 0 and no direction is "into" the wall: the way on leads between them.
  const double into = -out.dot(away);
  if (into > 0 && slope > kOneSided) out += into * away;
  return c < r ? Vec3(out + k_w * (r - c) * away) : out;
}

}  // namespace ariadne::guidance
