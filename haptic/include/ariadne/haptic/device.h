#pragma once
// A haptic device in the style of CHAI3D's generic haptic device: open/close, a capability record,
// position, velocity, buttons and a force command. Every call reports failure through DeviceStatus;
// none throws, so the 1 kHz loop can call them directly.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>

#include "ariadne/guidance/mapping.h"

namespace ariadne::haptic {

using Vec3 = Eigen::Vector3d;
using guidance::WorkspaceMapping;

enum class DeviceStatus : std::uint8_t {
  Ok,
  NotOpen,      // the call needs open() first
  Unavailable,  // the hardware (or its driver) is not there
  BadValue,     // a non-finite or out-of-range argument was refused
  Fault,        // the device reported an error (amplifier, encoder, ...)
  Stalled,      // waitTick: the device's servo clock did not tick in time
};
const char* toString(DeviceStatus s) noexcept;

// Setup: a device that cannot be opened or fails its checks; what() says which and why.
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class HapticDevice {
 public:
  virtual ~HapticDevice() = default;
  virtual const char* name() const noexcept = 0;
  virtual DeviceStatus open() noexcept = 0;
  virtual DeviceStatus close() noexcept = 0;
  virtual const DeviceCapabilities& capabilities() const noexcept = 0;
  // Device frame, metres and metres per second.
  virtual DeviceStatus position(Vec3& p) const noexcept = 0;
  virtual DeviceStatus velocity(Vec3& v) const noexcept = 0;
  virtual DeviceStatus buttons(std::uint32_t& mask) const noexcept = 0;
  // The stylus's orientation in the device frame (a gimbal's read-out), for a device whose
  // capabilities say `orientation`; identity and Unavailable for one that senses none.
  virtual DeviceStatus orientation(Eigen::Quaterniond& q) const noexcept {
    q.setIdentity();
    return DeviceStatus::Unavailable;
  }
  // The stylus's angular velocity (device frame, rad/s), for a device that senses it.
  virtual DeviceStatus angularVelocity(Vec3& w) const noexcept {
    w.setZero();
    return DeviceStatus::Unavailable;
  }
  // Newtons in the device frame. Devices clamp at their own limit; Ariadne's ForceFilter has
  // already clamped and rate-limited before this call.
  virtual DeviceStatus setForce(const Vec3& f) noexcept = 0;
  // N·m on the stylus (device frame), for a device whose capabilities have a max_torque; one
  // that turns the stylus about z only renders z. Unavailable on a device with no torque output.
  virtual DeviceStatus setTorque(const Vec3& /*tau*/) noexcept { return DeviceStatus::Unavailable; }
  // A device that paces its own servo loop (OpenHaptics' scheduler, DHD's) says so, and then
  // clocks the client's loop: waitTick blocks until its next tick, at most timeout_ns, and says
  // Stalled when none came. Others keep these defaults and the client's timer clocks the loop.
  virtual bool pacesLoop() const noexcept { return false; }
  virtual DeviceStatus waitTick(std::int64_t /*timeout_ns*/) noexcept { return DeviceStatus::Ok; }
};

// What a simulated hand pushes on: a device whose physics the loop steps (the simulated device,
// or a plug-in that offers device_plugin.h's simulation hooks). Real-time safe: no allocation,
// no lock, no throw; non-finite arguments are ignored or read as zero.
class SimulatedStylus {
 public:
  virtual ~SimulatedStylus() = default;
  virtual void setHandForce(const Vec3& f) noexcept = 0;
  virtual void addMass(double kg) noexcept = 0;  // the hand's mass rides on the stylus
  virtual void place(const Vec3& p, const Vec3& v) noexcept = 0;
  virtual void step(double dt) noexcept = 0;
  virtual Vec3 motorForce() const noexcept = 0;  // what the motors hold now
  // The hand turns the stylus to q (device frame); a device with no rotational axis ignores it.
  virtual void turn(const Eigen::Quaterniond& /*q*/) noexcept {}
  // A device whose motors turn the stylus (a turning axis): the hand's torque on it, its
  // inertia riding on the axis, the motors' torque now. Others ignore them and hold none.
  virtual void setHandTorque(const Vec3& /*tau*/) noexcept {}
  virtual void addInertia(double /*kg_m2*/) noexcept {}
  virtual Vec3 motorTorque() const noexcept { return Vec3::Zero(); }
};

// What is wrong with a reading (nullptr: nothing): a status other than Ok (named as toString
// names it), a non-finite position or velocity ("nan"), a position further outside the
// workspace than the workspace is wide ("out-of-range"). Real-time safe.
const char* readingProblem(const DeviceCapabilities& caps, DeviceStatus position, DeviceStatus velocity, const Vec3& p,
                           const Vec3& v) noexcept;

}  // namespace ariadne::haptic
