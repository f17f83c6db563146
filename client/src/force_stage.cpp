#include "force_stage.h"

#include <algorithm>

#include "ariadne/guidance/heading.h"

namespace ariadne::client {

void ForceStage::configure(const DeviceCapabilities& caps, const guidance::GuidanceGains& gains,
                           const guidance::WorkspaceMapping& mapping, bool contact, const haptic::ContactParams& params,
                           CollisionChecker& checker, const guidance::ClearanceField* field, const Vec3& start,
                           int dim) {
  mapping_ = &mapping;
  max_force_ = caps.max_force;
  contact_on_ = contact;
  renderer_.configure(caps, gains, 0.5, mapping);
  renderer_.setClearance(field);
  if (contact) {
    contact_.configure(caps, mapping, checker.robotRadius(dim), params);
    contact_.prepare(checker);
    contact_.reset(&checker, start);
  }
}

void ForceStage::prepareWorld(CollisionChecker& checker) const {
  if (contact_on_) contact_.prepare(checker);
}

// Real-time safe.
void ForceStage::setWorld(CollisionChecker* checker, const guidance::ClearanceField* field) noexcept {
  if (contact_on_) contact_.setWorld(checker);
  renderer_.setClearance(field);
}

// Real-time safe.
void ForceStage::resetContact(CollisionChecker* checker, const Vec3& q) noexcept {
  if (contact_on_) contact_.reset(checker, q);
}

// Real-time safe: no allocation, no lock, no throw.
ForceStage::Out ForceStage::step(const Vec3& p, const Vec3& v, double dt, double gain, double damping,
                                 double resume) noexcept {
  const guidance::WorkspaceMapping& m = *mapping_;
  Out o;
  o.qd = m.toScene(p);
  o.vq = m.velocityToScene(v);
  o.fc = contact_on_ ? contact_.update(o.qd, v, dt) : Vec3::Zero();
  o.q = contact_on_ ? contact_.proxy() : o.qd;
  // Guidance (faded by the watchdog) and contact add before the one filter.
  const Vec3 qm = guidance::headingInto(o.q, heading_lo_, heading_period_);
  Vec3 f = m.forceToDevice(renderer_.render(qm, o.vq, dt, o.fc / m.force_scale, gain)) - damping * v;
  if (!f.allFinite()) f.setZero();
  const double n = f.norm();
  if (n > max_force_) f *= max_force_ / n;
  if (resume < 1) f *= resume;
  o.f = f;
  return o;
}

}  // namespace ariadne::client
