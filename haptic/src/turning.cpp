#include "ariadne/haptic/turning.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ariadne/common/scene.h"

namespace ariadne::haptic {

namespace {
// The yaw of q about the device's z (the turn of its x axis in the x-y plane). Real-time safe.
double yawOf(const Eigen::Quaterniond& q) noexcept {
  const Vec3 x = q * Vec3::UnitX();
  return std::atan2(x.y(), x.x());
}
DeviceStatus worse(DeviceStatus a, DeviceStatus b) noexcept { return a != DeviceStatus::Ok ? a : b; }
}  // namespace

TurningAxes::TurningAxes(double lever) : lever_(lever) {
  if (!(lever > 0) || !std::isfinite(lever)) throw std::invalid_argument("turning axes: the lever must be > 0 m");
}

void TurningAxes::reset(const HapticDevice& device) noexcept {
  Eigen::Quaterniond q;
  zero_ = last_ = device.orientation(q) == DeviceStatus::Ok ? yawOf(q) : 0.0;
  turned_ = 0;
}

DeviceStatus TurningAxes::read(const HapticDevice& device, Vec3& p, Vec3& v) noexcept {
  const DeviceStatus s = worse(device.position(p), device.velocity(v));
  return worse(s, readTurn(device, p, v));
}

DeviceStatus TurningAxes::readTurn(const HapticDevice& device, Vec3& p, Vec3& v) noexcept {
  DeviceStatus s = DeviceStatus::Ok;
  Eigen::Quaterniond q;
  Vec3 w = Vec3::Zero();
  const DeviceStatus so = device.orientation(q), sw = device.angularVelocity(w);
  if (so == DeviceStatus::Ok && q.coeffs().allFinite()) {
    const double yaw = yawOf(q);
    turned_ += wrapAngle(yaw - last_);
    last_ = yaw;
  } else if (so != DeviceStatus::Unavailable) {
    s = worse(s, so);
  }
  p.z() = lever_ * turned_;
  v.z() = sw == DeviceStatus::Ok && std::isfinite(w.z()) ? lever_ * w.z() : 0.0;
  return s;
}

DeviceStatus TurningAxes::write(HapticDevice& device, const Vec3& f) noexcept {
  if (!f.allFinite()) {
    device.setTorque(Vec3::Zero());
    return worse(device.setForce(Vec3::Zero()), DeviceStatus::BadValue);
  }
  const DeviceStatus sf = device.setForce(Vec3(f.x(), f.y(), 0));
  const DeviceStatus st = device.setTorque(Vec3(0, 0, lever_ * f.z()));
  return worse(sf, st == DeviceStatus::Unavailable ? DeviceStatus::Ok : st);
}

Vec3 TurningAxes::felt(const SimulatedStylus& stylus) const noexcept {
  const Vec3 f = stylus.motorForce();
  return {f.x(), f.y(), stylus.motorTorque().z() / lever_};
}

double shownArc(double arc, double f_arc, double k, double max_force) noexcept {
  const double reach = max_force / k;
  return arc + std::clamp(f_arc / k, -reach, reach);
}

void stepSimulatedTurningHand(SimulatedStylus& device, SimulatedOperator& person, const TurningAxes& axes,
                              const Vec3& p, const Vec3& v, bool colliding, double dt, const Vec3& seen) noexcept {
  const Vec3 h = person.handForce(dt, p, v, axes.felt(device), colliding, seen);
  device.setHandForce(Vec3(h.x(), h.y(), 0));
  device.setHandTorque(Vec3(0, 0, axes.lever() * h.z()));
  device.step(dt);
}

}  // namespace ariadne::haptic
