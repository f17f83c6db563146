// Methods 1 and 2. Real-time: tick() allocates nothing, takes no lock, never throws.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ariadne/guidance/ball_guidance.h"
#include "ariadne/guidance/clearance.h"
#include "ariadne/guidance/path_guidance.h"
#include "ariadne/guidance/primitives.h"

namespace ariadne::guidance {

const char* toString(GuidanceState s) noexcept {
  switch (s) {
    case GuidanceState::Idle: return "idle";
    case GuidanceState::Tracking: return "tracking";
    case GuidanceState::Straying: return "straying";
    case GuidanceState::InObstacle: return "in-obstacle";
    case GuidanceState::OutOfBounds: return "out-of-bounds";
    case GuidanceState::OutOfModel: return "out-of-model";
    case GuidanceState::AtGoal: return "at-goal";
    case GuidanceState::AtWindowEnd: return "at-window-end";
  }
  return "?";
}

void PathGuidance::install(std::vector<Vec3> path, const GuidanceGains& gains) {
  if (path.size() < 2) throw std::invalid_argument("path guidance needs at least two points");
  path_.clear();
  for (const auto& p : path) {
    if (!p.allFinite()) throw std::invalid_argument("path guidance: a path point is not finite");
    // A zero-length segment has no direction and no R_s: drop repeated points.
    if (path_.empty() || (p - path_.back()).norm() > 1e-9) path_.push_back(p);
  }
  if (path_.size() < 2) throw std::invalid_argument("path guidance needs two distinct points");
  g_ = gains;
  segment_ = 0;
  acquired_ = false;
}

// Real-time safe.
GuidanceTick PathGuidance::tick(const Vec3& q, const Vec3& v) noexcept {
  GuidanceTick t;
  if (path_.size() < 2) return t;
  const std::size_t last = path_.size() - 2;  // index of the last segment
  if (!acquired_) {                           // the nearest segment, the later on a tie
    double best = INFINITY;
    for (std::size_t k = 0; k <= last; ++k) {
      const double d = (projectOnSegment(q, path_[k], path_[k + 1]).closest - q).squaredNorm();
      if (d <= best) {
        best = d;
        segment_ = k;
      }
    }
    acquired_ = true;
  }
  // Hand-over (eqs 5–7): move on to sb when the user is past sa and inside R_sb. At a turn sharper
  // than a right angle, walking along sb makes L_sa shrink again, so sb is also taken when it is
  // the nearer segment; back to the previous one only when behind sa and nearer to it.
  auto distTo = [&](std::size_t k, double& L) {
    const auto p = projectOnSegment(q, path_[k], path_[k + 1]);
    L = p.L;
    return (p.closest - q).norm();
  };
  for (int guard = 0; guard < 4; ++guard) {
    double La, Lb, Lp;
    const double da = distTo(segment_, La);
    if (segment_ < last) {
      const double db = distTo(segment_ + 1, Lb);
      if ((La > 1 && Lb >= 0) || (db < da && Lb >= 0 && Lb <= 1)) {
        ++segment_;
        continue;
      }
    }
    if (segment_ > 0 && La < 0 && distTo(segment_ - 1, Lp) < da && Lp <= 1) {
      --segment_;
      continue;
    }
    break;
  }
  const Vec3& a = path_[segment_];
  const Vec3& b = path_[segment_ + 1];
  const auto pa = projectOnSegment(q, a, b);
  t.cell = static_cast<std::int32_t>(segment_);
  t.next = static_cast<std::int32_t>(std::min(segment_ + 1, last));
  t.state = GuidanceState::Tracking;
  // F_g: on along the path (the directed force, the goal snap); F_c: onto it (the segment's and
  // the vertex's attraction); F_r: back from before its start.
  Vec3 fg = Vec3::Zero(), fc = Vec3::Zero(), fr = Vec3::Zero();
  if (segment_ == last && (q - b).norm() <= g_.r_snap) {  // the goal vertex: snap
    t.state = GuidanceState::AtGoal;
    fg = pointAttraction(q, b, g_.k_t, g_.r_snap);
  } else if (pa.L >= 0 && pa.L <= 1) {  // R_sa: segment attraction plus the directed force (eq. 8)
    const Vec3 v_f = pa.closest - q;
    if (v_f.norm() <= g_.r_f) {
      const Vec3 u = (b - a).normalized();
      fg = speedFade(v.dot(u), g_.v_g) * g_.k_dir * u;  // as local channels' F_g
      fc = g_.k_f * v_f;
    } else {
      t.state = GuidanceState::OutOfBounds;
    }
  } else if (pa.L > 1) {
    // Past the end of sa and not in R_sb: R_p, the vertex; at the last vertex, the goal snap.
    if (segment_ == last) t.state = GuidanceState::AtGoal;
    (segment_ == last ? fg : fc) = pointAttraction(q, b, g_.k_t, g_.r_t);
    if (fg.isZero() && fc.isZero() && t.state != GuidanceState::AtGoal) t.state = GuidanceState::OutOfBounds;
  } else {  // before the start of the path
    fr = pointAttraction(q, a, g_.k_t, g_.r_t);
    t.state = GuidanceState::OutOfBounds;
  }
  t.setForce(fg, fc, fr, damping(v, g_.k_d));
  return t;
}

void BallGuidance::install(std::vector<Cell> channel, const Vec3& goal, int dim, const GuidanceGains& gains) {
  if (channel.empty()) throw std::invalid_argument("ball guidance needs a channel of at least one cell");
  centre_.clear();
  width_.clear();
  for (const auto& c : channel) {
    centre_.push_back(c.centre);
    width_.push_back(c.width(dim));
  }
  goal_ = goal;
  g_ = gains;
  current_ = 0;
  acquired_ = false;
  field_ = nullptr;
  ahead_from_ = std::size_t(-1);
}

// Real-time safe.
Vec3 BallGuidance::home(std::size_t j) const noexcept {
  return field_ ? restPoint(*field_, centre_[j], 0.5 * width_[j]) : centre_[j];
}

// Real-time safe: at most kLookAhead field reads when current_ or the field changed.
const Vec3& BallGuidance::ahead(std::size_t j) noexcept {
  // No field and an empty one (serial 0) both leave the centres where they are.
  const std::uint64_t serial = field_ ? field_->serial() : 0;
  if (ahead_from_ != current_ || ahead_serial_ != serial) {
    ahead_from_ = current_;
    ahead_serial_ = serial;
    for (std::size_t k = 0; k < kLookAhead && current_ + 1 + k < centre_.size(); ++k)
      ahead_[k] = home(current_ + 1 + k);
  }
  return ahead_[j - current_ - 1];
}

// Real-time safe.
GuidanceTick BallGuidance::tick(const Vec3& q, const Vec3& v) noexcept {
  GuidanceTick t;
  if (centre_.empty()) return t;
  const std::size_t last = centre_.size() - 1;
  if (!acquired_) {  // the nearest ball, the later on a tie
    double best = INFINITY;
    for (std::size_t j = 0; j <= last; ++j) {
      const double d = (centre_[j] - q).squaredNorm();
      if (d <= best) {
        best = d;
        current_ = j;
      }
    }
    acquired_ = true;
  }
  // Step 3: entering B_home of a later cell makes it current (a look-ahead of a few cells lets a
  // fast hand skip a small cell without losing the thread).
  for (std::size_t j = std::min(last, current_ + kLookAhead); j > current_; --j)
    if ((ahead(j) - q).norm() <= 0.5 * width_[j]) {
      current_ = j;
      break;
    }
  // A hand outside B_next that stands in the home ball of a cell further on (it went round a
  // turn across more small cells than the look-ahead holds) takes up the thread there: that ball
  // is free, so nothing lies between. Bounded, and cheap: a ball is read only when the hand is
  // within its cell width of the ball's own centre.
  if (current_ < last && (ahead(current_ + 1) - q).norm() > width_[current_] + 0.5 * width_[current_ + 1])
    for (std::size_t j = std::min(last, current_ + kCatchUp); j > current_ + kLookAhead; --j)
      if ((centre_[j] - q).norm() <= width_[j] && (home(j) - q).norm() <= 0.5 * width_[j]) {
        current_ = j;
        break;
      }
  t.cell = static_cast<std::int32_t>(current_);
  if (current_ == last || (goal_ - q).norm() <= g_.r_snap) {  // the goal cell: snap to the goal vertex
    t.state = GuidanceState::AtGoal;
    t.next = t.cell;
    t.setForce(pointAttraction(q, goal_, g_.k_t, std::max(g_.r_t, width_[last])), Vec3::Zero(), Vec3::Zero(),
               damping(v, g_.k_d));
    return t;
  }
  const std::size_t i = current_;
  t.next = static_cast<std::int32_t>(i + 1);
  t.state = GuidanceState::Tracking;
  const Vec3 b_next = ahead(i + 1);
  const Vec3 v_b = b_next - q;
  t.aim = b_next;
  const double d = v_b.norm();
  const double r_home = 0.5 * width_[i + 1];
  const double r_next = width_[i] + 0.5 * width_[i + 1];
  Vec3 f = Vec3::Zero();
  // Eq. 9, with k_c·v_c read as damping that opposes the velocity.
  if (d > r_next) {
    f = (g_.k_b + g_.k_o * (d - r_next)) * (v_b / d);
    t.state = GuidanceState::Straying;
  } else if (d > r_home) {
    f = g_.k_b * (v_b / d);
  }
  t.setForce(f, Vec3::Zero(), Vec3::Zero(), damping(v, g_.k_d));  // eq. 9: on to the next ball
  return t;
}

}  // namespace ariadne::guidance
