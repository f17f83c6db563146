#include "ariadne/guidance/safety.h"

#include <cmath>
#include <stdexcept>

namespace ariadne::guidance {

void checkGains(const GuidanceGains& g, const DeviceCapabilities& caps) {
  auto atMost = [](double v, double limit, const char* name, const char* what) {
    if (!(v >= 0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("gain ") + name + " must be a finite number >= 0");
    if (v > limit)
      throw std::invalid_argument(std::string("gain ") + name + " = " + std::to_string(v) + " exceeds the device's " +
                                  what + " " + std::to_string(limit));
  };
  for (auto [v, n] :
       {std::pair{g.k_c, "k_c"}, {g.k_r, "k_r"}, {g.k_f, "k_f"}, {g.k_t, "k_t"}, {g.k_o, "k_o"}, {g.k_w, "k_w"}})
    atMost(v, caps.max_stiffness, n, "max stiffness");
  atMost(g.k_d, caps.max_damping, "k_d", "max damping");
  if (!(g.tau_w >= 0) || !std::isfinite(g.tau_w)) throw std::invalid_argument("tau_w must be a finite time >= 0");
  atMost(g.k_d + g.k_w * g.tau_w, caps.max_damping, "k_d + k_w*tau_w", "max damping");
  for (auto [v, n] : {std::pair{g.k_g, "k_g"}, {g.k_dir, "k_dir"}, {g.k_b, "k_b"}})
    atMost(v, caps.max_force, n, "max force");
  if (!(g.v_g > 0)) throw std::invalid_argument("speed v_g must be > 0 (+infinity: a constant F_g)");
  if (!(g.r_f > 0) || !(g.r_t > 0) || !(g.r_snap > 0))
    throw std::invalid_argument("influence radii r_f, r_t and r_snap must be > 0");
}

void ForceFilter::configure(const DeviceCapabilities& caps, double ramp_s) {
  if (!(caps.max_force > 0) || !(caps.max_force_rate > 0))
    throw std::invalid_argument("device max_force and max_force_rate must be > 0");
  if (!(ramp_s >= 0)) throw std::invalid_argument("engage ramp time must be >= 0");
  max_force_ = caps.max_force;
  max_rate_ = caps.max_force_rate;
  ramp_s_ = ramp_s;
  since_engage_ = ramp_s;
  last_.setZero();
}

void ForceFilter::engage() noexcept { since_engage_ = 0; }

Eigen::Vector3d ForceFilter::apply(const Eigen::Vector3d& force, double dt) noexcept {
  return apply(force, Eigen::Vector3d::Zero(), dt);
}

Eigen::Vector3d ForceFilter::apply(const Eigen::Vector3d& force, const Eigen::Vector3d& unramped, double dt) noexcept {
  flags_ = kFilterNone;
  if (!(dt > 0) || !std::isfinite(dt)) dt = 0;
  Eigen::Vector3d f = force;
  if (!f.allFinite()) {
    f.setZero();
    flags_ |= kFilterNonFinite;
  }
  // Engage ramp: smoothstep from 0 to 1 over ramp_s.
  if (since_engage_ < ramp_s_) {
    since_engage_ += dt;
    const double s = std::min(1.0, since_engage_ / ramp_s_);
    f *= s * s * (3 - 2 * s);
    flags_ |= kFilterRamping;
  }
  if (unramped.allFinite()) f += unramped;
  else flags_ |= kFilterNonFinite;
  const double n = f.norm();
  if (n > max_force_) {
    f *= max_force_ / n;
    flags_ |= kFilterSaturated;
  }
  const Eigen::Vector3d step = f - last_;
  const double maxStep = max_rate_ * dt;
  if (step.norm() > maxStep) {
    f = last_ + step * (maxStep / step.norm());
    flags_ |= kFilterRateLimited;
  }
  if (!f.allFinite()) {  // cannot happen with finite inputs; the last line of defence
    f.setZero();
    flags_ |= kFilterNonFinite;
  }
  last_ = f;
  return f;
}

}  // namespace ariadne::guidance

#include "ariadne/guidance/renderer.h"

namespace ariadne::guidance {

void GuidanceRenderer::replace(GuidanceMethod* method) noexcept {
  if (!method_ || !method) {
    select(method);
    return;
  }
  method_ = method;
  method_->reset();  // it re-acquires the user in its new data on the next tick
}

void GuidanceRenderer::configure(const DeviceCapabilities& caps, const GuidanceGains& gains, double ramp_s,
                                 const WorkspaceMapping& mapping) {
  checkGains(feltGains(gains, mapping), caps);
  DeviceCapabilities inScene = caps;
  inScene.max_force /= mapping.force_scale;
  inScene.max_force_rate /= mapping.force_scale;
  filter_.configure(inScene, ramp_s);
  k_w_ = gains.k_w;
  tau_w_ = gains.tau_w;
}

void GuidanceRenderer::select(GuidanceMethod* method) noexcept {
  method_ = method;
  if (method_) method_->reset();
  filter_.engage();
}

Eigen::Vector3d GuidanceRenderer::render(const Eigen::Vector3d& q, const Eigen::Vector3d& v, double dt,
                                         const Eigen::Vector3d& contact, double gain) noexcept {
  if (method_) method_->useClearance(clearance_);
  tick_ = method_ ? method_->tick(q, v) : GuidanceTick{};
  // At the goal the snap leads to a free configuration the user chose, however near a wall.
  if (method_ && clearance_ && tick_.state != GuidanceState::AtGoal) {
    const Vec3 kept = keepClearance(*clearance_, q, tick_.force, k_w_, tick_.aim, v, tau_w_, tick_.aim_on_line);
    tick_.parts.wall = kept - tick_.force;
    tick_.force = kept;
  }
  return filter_.apply(tick_.force * gain, contact, dt);
}

}  // namespace ariadne::guidance
