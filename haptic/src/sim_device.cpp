#include "ariadne/haptic/sim_device.h"

#include "ariadne/common/rotation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ariadne::haptic {

SimulatedDevice::SimulatedDevice(const SimDeviceParams& p) : p_(p), mass_(p.mass) {
  if (!(p.mass > 0)) throw std::invalid_argument("simulated device: mass must be > 0");
  if (!(p.coulomb >= 0) || !(p.viscous >= 0) || !(p.wall_stiffness >= 0) || !(p.wall_damping >= 0))
    throw std::invalid_argument("simulated device: friction and wall figures must be >= 0");
  if (!(p.caps.max_force > 0)) throw std::invalid_argument("simulated device: max force must be > 0");
  if (!(p.caps.max_torque >= 0) || !std::isfinite(p.caps.max_torque))
    throw std::invalid_argument("simulated device: max torque must be >= 0");
  if (!(p.yaw_inertia >= 0) || !(p.yaw_coulomb >= 0) || !(p.yaw_viscous >= 0) || !std::isfinite(p.yaw_inertia))
    throw std::invalid_argument("simulated device: the turning axis's inertia and friction must be >= 0");
  if (p.caps.max_torque > 0 && !(p.yaw_inertia > 0))
    throw std::invalid_argument("simulated device: a torque needs a turning axis (an inertia > 0)");
  inertia_ = p.yaw_inertia;
  pos_ = (p.caps.workspace_lo + p.caps.workspace_hi) / 2;
}

SimDeviceParams SimDeviceParams::turning(SimDeviceParams p, double lever, bool torque) {
  if (!(lever > 0) || !std::isfinite(lever)) throw std::invalid_argument("simulated device: lever must be > 0 m");
  p.yaw_inertia = p.mass * lever * lever;
  p.yaw_coulomb = p.coulomb * lever;
  p.yaw_viscous = p.viscous * lever * lever;
  p.caps.max_torque = torque ? p.caps.max_force * lever : 0.0;
  p.caps.orientation = true;
  p.caps.dof_in = 6;  // the stylus's position and orientation
  if (torque) p.caps.dof_out = std::max(p.caps.dof_out, 4);
  return p;
}

DeviceStatus SimulatedDevice::open() noexcept {
  open_ = true;
  motor_.setZero();
  torque_ = 0;
  return DeviceStatus::Ok;
}
DeviceStatus SimulatedDevice::close() noexcept {
  if (!open_) return DeviceStatus::NotOpen;
  open_ = false;
  motor_.setZero();
  torque_ = 0;
  return DeviceStatus::Ok;
}
DeviceStatus SimulatedDevice::position(Vec3& p) const noexcept {
  if (!open_) return DeviceStatus::NotOpen;
  p = pos_;
  return DeviceStatus::Ok;
}
DeviceStatus SimulatedDevice::velocity(Vec3& v) const noexcept {
  if (!open_) return DeviceStatus::NotOpen;
  v = vel_;
  return DeviceStatus::Ok;
}
DeviceStatus SimulatedDevice::buttons(std::uint32_t& mask) const noexcept {
  if (!open_) return DeviceStatus::NotOpen;
  mask = buttons_;
  return DeviceStatus::Ok;
}
DeviceStatus SimulatedDevice::orientation(Eigen::Quaterniond& q) const noexcept {
  q = turnsAxis() ? Eigen::Quaterniond(Eigen::AngleAxisd(yaw_, Vec3::UnitZ())) * turned_ : turned_;
  if (!p_.caps.orientation) {
    q.setIdentity();
    return DeviceStatus::Unavailable;
  }
  return open_ ? DeviceStatus::Ok : DeviceStatus::NotOpen;
}
DeviceStatus SimulatedDevice::angularVelocity(Vec3& w) const noexcept {
  w.setZero();
  if (!turnsAxis()) return DeviceStatus::Unavailable;
  if (!open_) return DeviceStatus::NotOpen;
  w.z() = yaw_rate_;
  return DeviceStatus::Ok;
}
DeviceStatus SimulatedDevice::setTorque(const Vec3& tau) noexcept {
  if (!(p_.caps.max_torque > 0)) return DeviceStatus::Unavailable;
  if (!open_) return DeviceStatus::NotOpen;
  if (!tau.allFinite()) {
    torque_ = 0;
    return DeviceStatus::BadValue;
  }
  torque_ = std::clamp(tau.z(), -p_.caps.max_torque, p_.caps.max_torque);
  return DeviceStatus::Ok;
}
void SimulatedDevice::setHandTorque(const Vec3& tau) noexcept { hand_torque_ = std::isfinite(tau.z()) ? tau.z() : 0.0; }
void SimulatedDevice::addInertia(double kg_m2) noexcept {
  if (kg_m2 > 0 && std::isfinite(kg_m2)) inertia_ += kg_m2;
}
void SimulatedDevice::turn(const Eigen::Quaterniond& q) noexcept {
  if (const auto u = unitRotation(q, 1e-6)) turned_ = *u;
}
DeviceStatus SimulatedDevice::setForce(const Vec3& f) noexcept {
  if (!open_) return DeviceStatus::NotOpen;
  if (!f.allFinite()) {
    motor_.setZero();
    return DeviceStatus::BadValue;
  }
  const double n = f.norm();
  motor_ = n > p_.caps.max_force ? Vec3(f * (p_.caps.max_force / n)) : f;
  return DeviceStatus::Ok;
}

void SimulatedDevice::setHandForce(const Vec3& f) noexcept { hand_ = f.allFinite() ? f : Vec3::Zero(); }
void SimulatedDevice::addMass(double kg) noexcept {
  if (kg > 0 && std::isfinite(kg)) mass_ += kg;
}
void SimulatedDevice::place(const Vec3& p, const Vec3& v) noexcept {
  if (p.allFinite()) pos_ = p;
  vel_ = v.allFinite() ? v : Vec3::Zero();
}

void SimulatedDevice::step(double dt) noexcept {
  if (!(dt > 0) || !std::isfinite(dt)) return;
  Vec3 f = hand_ + (open_ ? motor_ : Vec3::Zero()) - p_.viscous * vel_;
  for (int a = 0; a < 3; ++a) {
    const double below = p_.caps.workspace_lo[a] - pos_[a], above = pos_[a] - p_.caps.workspace_hi[a];
    if (below > 0) f[a] += p_.wall_stiffness * below - p_.wall_damping * std::min(0.0, vel_[a]);
    if (above > 0) f[a] -= p_.wall_stiffness * above + p_.wall_damping * std::max(0.0, vel_[a]);
  }
  const Vec3 free = vel_ + (dt / mass_) * f;
  const double stop = (dt / mass_) * p_.coulomb, speed = free.norm();
  vel_ = speed <= stop ? Vec3::Zero() : Vec3(free * (1 - stop / speed));
  pos_ += dt * vel_;
  if (!pos_.allFinite() || !vel_.allFinite()) {  // cannot happen with finite inputs; stay safe
    pos_ = (p_.caps.workspace_lo + p_.caps.workspace_hi) / 2;
    vel_.setZero();
  }
  if (turnsAxis()) stepYaw(dt);
}

// The turning axis as the stylus: semi-implicit Euler, Coulomb friction implicit.
void SimulatedDevice::stepYaw(double dt) noexcept {
  const double tau = hand_torque_ + (open_ ? torque_ : 0.0) - p_.yaw_viscous * yaw_rate_;
  const double free = yaw_rate_ + (dt / inertia_) * tau, stop = (dt / inertia_) * p_.yaw_coulomb;
  yaw_rate_ = std::fabs(free) <= stop ? 0.0 : free - std::copysign(stop, free);
  yaw_ += dt * yaw_rate_;
  if (!std::isfinite(yaw_) || !std::isfinite(yaw_rate_)) yaw_ = yaw_rate_ = 0;
}

}  // namespace ariadne::haptic
