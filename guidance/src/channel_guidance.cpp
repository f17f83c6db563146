// Real-time: tick() and everything it calls allocate nothing, take no lock and never throw.
#include "ariadne/guidance/channel_guidance.h"

#include <cmath>

#include "ariadne/guidance/primitives.h"

namespace ariadne::guidance {
namespace {

// From q to the nearest point of the cell's box, and how far that is.
Vec3 backInto(const Cell& c, const Vec3& q, int dim) noexcept {
  Vec3 e = Vec3::Zero();
  for (int a = 0; a < dim; ++a) {
    const double lo = c.centre[a] - 0.5 * c.size[a], hi = c.centre[a] + 0.5 * c.size[a];
    e[a] = std::clamp(q[a], lo, hi) - q[a];
  }
  return e;
}

}  // namespace

void ChannelGuidance::install(const CellModel* model, const GuidanceGains& gains) noexcept {
  model_ = model;
  g_ = gains;
  reset();
}

void ChannelGuidance::reset() noexcept {
  prev_ = cur_ = next_ = hint_ = -1;
  path_ = LocalPath{};
}

void ChannelGuidance::enter(std::int32_t cell, bool fromPrevious, const Vec3& q) noexcept {
  const CellModel& m = *model_;
  const LocalSegment previous = seg_;
  const bool join = fromPrevious && cur_ >= 0 && next_ == cell;
  prev_ = join ? cur_ : -1;
  cur_ = cell;
  next_ = m.nextCell(cell);
  ++transitions_;
  if (next_ < 0) {  // the goal cell (or a local minimum, which the planner rules out)
    path_ = LocalPath{};
    return;
  }
  seg_ = localSegment(m.cells[cur_], m.cells[next_], m.dim);
  if (g_.paper_local_paths) {
    path_ = join ? joinPath(previous, seg_, m.cells[cur_]) : firstPath(seg_);
  } else {
    const std::int32_t after = m.nextCell(next_);
    const std::int32_t beyond = after >= 0 ? m.nextCell(after) : -1;
    // From where the user is: from the previous cell's centre the path would first pull the
    // hand sideways, back to a line it has already left.
    path_ = portalPath(prev_ >= 0 ? &m.cells[prev_] : nullptr, m.cells[cur_], m.cells[next_],
                       after >= 0 ? &m.cells[after] : nullptr, m.dim, beyond >= 0 ? &m.cells[beyond] : nullptr,
                       PortalContext{&q, &m, {prev_ >= 0 ? prev_ : cur_, cur_, next_, after, beyond}});
  }
}

// Real-time safe.
GuidanceTick ChannelGuidance::tick(const Vec3& q, const Vec3& v) noexcept {
  GuidanceTick t;
  if (!model_ || model_->cells.empty()) return t;
  const CellModel& m = *model_;
  const Vec3 Fd = damping(v, g_.k_d);

  // Out of the model: pushed back towards the bounds.
  const std::int32_t at = m.locate(q, hint_ >= 0 ? hint_ : cur_);
  if (at < 0) {
    Vec3 inside = q;
    for (int a = 0; a < m.dim; ++a) inside[a] = std::clamp(q[a], m.lo[a], m.hi[a]);
    t.state = GuidanceState::OutOfModel;
    t.setForce(Vec3::Zero(), Vec3::Zero(), g_.k_r * (inside - q), Fd);
    t.cell = cur_;
    t.next = next_;
    return t;
  }
  hint_ = at;

  // Transitions of the FSM.
  if (cur_ < 0) {
    if (m.passable(at)) enter(at, false, q);  // acquire
  } else if (at == next_) {
    enter(at, true, q);  // entering the next cell: c_o <- c_c, c_c <- c_n
  } else if (at != cur_ && at != prev_ && m.passable(at) &&
             (!m.adjacent(cur_, at) ||
              (m.cells[at].potential < m.cells[cur_].potential && m.cells[at].transparency >= 1.0))) {
    // Somewhere else entirely (a jump, a reconnection), or on beside the channel into a wholly
    // free cell nearer the goal (a wide corridor the hand takes along its other side): the
    // harmonic function leads on from there, so pulling the hand back would only hold it
    // against itself. A cell that may hold a wall is strayed into, as eq. 24 has it.
    enter(at, false, q);
  }
  t.cell = cur_;
  t.next = next_;
  if (cur_ < 0) {  // started inside C_O: nothing to follow yet, only damping
    t.state = GuidanceState::InObstacle;
    t.setForce(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Fd);
    return t;
  }

  // At the goal: snap to the goal vertex.
  if (cur_ == m.goal_cell) {
    t.state = GuidanceState::AtGoal;
    t.setForce(pointAttraction(q, m.goal, g_.k_t, INFINITY), Vec3::Zero(), Vec3::Zero(), Fd);
    return t;
  }
  // At the end of what the model holds (a window whose last cell is not the goal's, the next
  // window late): held at the cell's centre until it arrives, never pulled at the far goal.
  if (next_ < 0) {
    t.state = GuidanceState::AtWindowEnd;
    t.setForce(Vec3::Zero(), pointAttraction(q, m.cells[cur_].centre, g_.k_c, INFINITY), Vec3::Zero(), Fd);
    return t;
  }

  // F_g and F_c from the local path.
  const PathProjection pr = project(path_, q);
  // F_g fades with the speed along the local path (a hand that fast is carried by its own motion;
  // pulled on, it overshoots the turns).
  const Vec3 Fg = speedFade(v.dot(pr.direction), g_.v_g) * g_.k_g * pr.direction;
  Vec3 Fr = Vec3::Zero();
  const Cell& cc = m.cells[cur_];
  const double w = cc.width(m.dim);
  // Portal paths: in a wholly free cell the hand may stray a quarter of the cell's width from the
  // local path before F_c pulls (any point of the cell is free, and a pull across open space
  // only slows the hand); in a cell that holds a wall, and on the paper's paths, F_c is eq. 23's.
  const Vec3 off = pr.closest - q;
  const bool loose = !g_.paper_local_paths && cc.transparency >= 1.0;
  const double band = loose ? 0.25 * w : 0.0, dOff = off.norm();
  const Vec3 Fc = dOff > band ? Vec3(g_.k_c * ((dOff - band) / dOff) * off) : Vec3::Zero();
  if (at == cur_ || (at == prev_ && pr.L_first >= 0)) {
    t.state = GuidanceState::Tracking;  // on the local path through c_o into c_c
    t.aim = pr.closest;
    t.aim_on_line = true;
  } else if (pr.L_first < 0 && pr.piece == 0) {
    // Behind the start of the local path (eq. 26): pushed forward along it.
    t.state = GuidanceState::OutOfBounds;
    const double behind = -pr.L_first * (path_.points[1] - path_.points[0]).norm();
    Fr = g_.k_r * behind * pr.direction;
  } else {
    const Vec3 e = backInto(cc, q, m.dim);
    const double d = e.norm();
    const Vec3 u = d > 0 ? Vec3(e / d) : Vec3::Zero();
    if (m.passable(at)) {
      t.state = GuidanceState::Straying;  // eq. 24, linear penalty
      Fr = g_.k_r * d * u;
    } else {
      t.state = GuidanceState::InObstacle;  // eq. 25, cubic penalty (cubed in units of the cell)
      Fr = g_.k_r * (d + d * d * d / (w * w)) * u;
    }
  }
  t.setForce(Fg, Fc, Fr, Fd);
  return t;
}

}  // namespace ariadne::guidance
