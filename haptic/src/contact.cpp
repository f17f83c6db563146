#include "ariadne/haptic/contact.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ariadne::haptic {

namespace {
constexpr int kMaxSteps = 32;  // conservative-advancement steps a tick (each one distance query at most)
constexpr int kMaxSlides = 4;  // surfaces met in one tick: a corner of three, and one more
}  // namespace

void ContactRenderer::configure(const DeviceCapabilities& caps, const guidance::WorkspaceMapping& mapping,
                                double robot_radius, const ContactParams& p) {
  if (!(robot_radius > 0) || !std::isfinite(robot_radius))
    throw std::invalid_argument("contact: the robot's radius must be > 0 (got " + std::to_string(robot_radius) + ")");
  if (!(p.stiffness > 0 && p.stiffness <= caps.max_stiffness))
    throw std::invalid_argument("contact stiffness " + std::to_string(p.stiffness) +
                                " N/m is outside (0, the device's max_stiffness " + std::to_string(caps.max_stiffness) +
                                "]");
  if (!(p.damping >= 0 && p.damping <= caps.max_damping))
    throw std::invalid_argument("contact damping " + std::to_string(p.damping) +
                                " N·s/m is outside [0, the device's max_damping " + std::to_string(caps.max_damping) +
                                "]");
  if (!(p.skin > 0 && p.skin < 0.5)) throw std::invalid_argument("contact skin must be in (0, 0.5) robot radii");
  caps_ = caps;
  map_ = mapping;
  p_ = p;
  dim_ = mapping.dim;
  skin_ = p.skin * robot_radius;
  for (int k = 0; k < kLadder; ++k) ladder_[k] = skin_ / 4 * std::ldexp(1.0, k);
  // The probe directions: 32 round the circle in 2-D, the 26 neighbours of a cube's centre in 3-D.
  probe_count_ = 0;
  if (dim_ == 2) {
    for (int k = 0; k < 32; ++k) probes_[probe_count_++] = Vec3(std::cos(k * M_PI / 16), std::sin(k * M_PI / 16), 0);
  } else {
    for (int x = -1; x <= 1; ++x)
      for (int y = -1; y <= 1; ++y)
        for (int z = -1; z <= 1; ++z)
          if (x || y || z) probes_[probe_count_++] = Vec3(x, y, z).normalized();
  }
}

void ContactRenderer::prepare(CollisionChecker& checker) const {
  for (double r : ladder_) checker.proximity(checker.scene().init, r);
}

// The largest ladder radius that the checker certifies free around q, up to the smallest one that covers
// `need`; 0 when not even the smallest is (q is within a quarter skin of a surface, or in
// collision). That one first (free space: one query), then a bisection below it (a radius is
// clear whenever a larger one is): four queries at most where a scan down took up to twelve.
double ContactRenderer::certify(const Vec3& q, double need) noexcept {
  int top = 0;
  while (top + 1 < kLadder && ladder_[top] < need) ++top;
  const auto clear = [&](int k) {
    ++queries_;
    return checker_->proximity(q, ladder_[k]) == CollisionChecker::Proximity::Clear;
  };
  if (clear(top)) return ladder_[top];
  int lo = -1, hi = top;  // ladder_[lo] is clear (or lo = -1), ladder_[hi] is not
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    (clear(mid) ? lo : hi) = mid;
  }
  return lo >= 0 ? ladder_[lo] : 0.0;
}

void ContactRenderer::reset(CollisionChecker* checker, const Vec3& q) noexcept {
  proxy_ = q;
  state_ = ContactState::Free;
  depth_ = energy_ = 0;
  have_last_ = false;
  setWorld(checker);
}

void ContactRenderer::setWorld(CollisionChecker* checker) noexcept {
  checker_ = checker;
  if (!checker_ || !proxy_.allFinite()) return;
  ++queries_;
  inside_ = checker_->inCollision(proxy_);
  clear_lb_ = inside_ ? 0 : certify(proxy_, skin_);
}

// The direction away from the surfaces near q: minus the mean of the probe directions, a skin
// away, that collide. Zero when no probe does.
Vec3 ContactRenderer::normalAt(const Vec3& q) noexcept {
  Vec3 n = Vec3::Zero();
  for (int k = 0; k < probe_count_; ++k) {
    ++queries_;
    if (checker_->inCollision(q + skin_ * probes_[k])) n -= probes_[k];
  }
  const double len = n.norm();
  return len > 1e-9 ? Vec3(n / len) : Vec3::Zero();
}

// Conservative advancement towards target: each step is at most the certified clearance less an
// eighth of the skin, so the proxy can neither enter an obstacle nor pass through one. False when
// a surface stopped it.
bool ContactRenderer::advance(const Vec3& target) noexcept {
  for (int k = 0; k < kMaxSteps; ++k) {
    Vec3 r = target - proxy_;
    if (dim_ == 2) r.z() = 0;
    const double len = r.norm();
    if (len <= 1e-12) return true;
    const double margin = skin_ / 8;
    if (clear_lb_ - margin < len) clear_lb_ = certify(proxy_, len + margin);  // the bound no longer covers the step
    const double s = std::min(len, clear_lb_ - margin);
    if (s <= skin_ * 1e-3) return false;
    proxy_ += r * (s / len);
    clear_lb_ -= s;
  }
  return true;  // out of steps: the proxy lags this tick and catches up on the next
}

// The god-object step: advance, and at each surface met remove the part of the remaining motion
// that points into it (into every surface met so far, in a corner).
void ContactRenderer::move(const Vec3& target) noexcept {
  Vec3 normals[kMaxSlides];
  int met = 0;
  Vec3 goal = target;
  for (int slide = 0; slide < kMaxSlides; ++slide) {
    if (advance(goal)) return;
    const Vec3 n = normalAt(proxy_);
    if (n.isZero()) return;
    // Back out along the normal, so that sliding along the surface has room to step.
    const Vec3 out = proxy_ + n * (skin_ / 2);
    ++queries_;
    if (!checker_->inCollision(out)) {
      const double c = certify(out, skin_);
      if (c > clear_lb_) {
        proxy_ = out;
        clear_lb_ = c;
      }
    }
    normals[met++] = n;
    Vec3 r = goal - proxy_;
    Vec3 basis[kMaxSlides];
    int nb = 0;
    for (int j = 0; j < met; ++j) {
      if (r.dot(normals[j]) >= 0) continue;  // moving away from that surface
      Vec3 u = normals[j];
      for (int b = 0; b < nb; ++b) u -= u.dot(basis[b]) * basis[b];
      if (u.norm() > 1e-9) basis[nb++] = u.normalized();
    }
    for (int b = 0; b < nb; ++b) r -= r.dot(basis[b]) * basis[b];
    if (r.norm() <= 1e-12) return;
    goal = proxy_ + r;
  }
}

Vec3 ContactRenderer::update(const Vec3& q, const Vec3& v, double dt) noexcept {
  if (!checker_ || !q.allFinite() || !v.allFinite() || !(dt > 0)) {
    state_ = ContactState::Free;
    return Vec3::Zero();
  }
  Vec3 target = q;
  if (dim_ == 2) target.z() = proxy_.z();
  // Every question this tick is about the way from the proxy to the device: the probes a skin
  // around it, the certificates as far as the step.
  checker_->focus(proxy_, (target - proxy_).norm() + 2 * skin_);
  if (inside_) {  // nothing to push against from inside: follow the device until free
    proxy_ = target;
    ++queries_;
    inside_ = checker_->inCollision(proxy_);
    clear_lb_ = inside_ ? 0 : certify(proxy_, skin_);
  } else {
    move(target);
  }
  Vec3 off = target - proxy_;
  if (dim_ == 2) off.z() = 0;
  depth_ = off.norm();
  const Vec3 pp = map_.toDevice(proxy_), pd = map_.toDevice(target);
  Vec3 f = Vec3::Zero();
  if (depth_ <= skin_) {
    state_ = ContactState::Free;
    energy_ = 0;
  } else {
    state_ = ContactState::Touching;
    const Vec3 vp = have_last_ ? Vec3((pp - last_proxy_device_) / dt) : Vec3::Zero();
    f = p_.stiffness * (pp - pd) + p_.damping * (vp - v);
    // Passivity observer: the energy the contact has given the hand this episode. More than it
    // took (> 0) is damped away at once, within the device's damping limit.
    energy_ += f.dot(v) * dt;
    const double vv = v.squaredNorm();
    if (energy_ > 0 && vv > 1e-12) {
      const double alpha = std::min(caps_.max_damping, energy_ / (vv * dt));
      f -= alpha * v;
      energy_ -= alpha * vv * dt;
    }
    const double n = f.norm();
    if (n > caps_.max_force) f *= caps_.max_force / n;
  }
  last_proxy_device_ = pp;
  have_last_ = true;
  if (dim_ == 2) f.z() = 0;
  return f.allFinite() ? f : Vec3::Zero();
}

}  // namespace ariadne::haptic
