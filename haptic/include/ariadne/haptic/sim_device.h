#pragma once
// A simulated Phantom-Omni-like device: a point mass in the device's workspace box, with Coulomb
// and viscous friction, stiff damped walls at the workspace limits (the arm's joint stops) and the
// motors' force limit. The operator (or a test) pushes on it with setHandForce(); step() advances
// it by one tick. Figures and their sources: docs/experiment.md.
#include "ariadne/haptic/device.h"

namespace ariadne::haptic {

struct SimDeviceParams {
  DeviceCapabilities caps;       // workspace, force limit
  double mass = 0.045;           // kg, apparent mass at the stylus tip
  double coulomb = 0.26;         // N, back-drive friction (sticks below it, slides against it above)
  double viscous = 0.05;         // N·s/m
  double wall_stiffness = 3000;  // N/m beyond the workspace box
  double wall_damping = 10;      // N·s/m beyond the workspace box
  // caps.orientation: the stylus has a rotational axis (a gimbal the hand turns, turn(); no
  // torque): orientation() reads it.
  // yaw_inertia > 0: a turning axis about the stylus's z, which the hand turns with a torque
  // (setHandTorque) and, with caps.max_torque > 0, the motors drive (setTorque); orientation()
  // reads its yaw after any gimbal turn, angularVelocity() its rate. Its figures:
  double yaw_inertia = 0;  // kg·m² about the axis (0: none)
  double yaw_coulomb = 0;  // N·m of back-drive friction
  double yaw_viscous = 0;  // N·m·s
  // `p` with a turning axis whose figures are the point mass's on a lever of `lever` metres (a
  // force at the lever's end turns it as the same force moves the stylus) and, with `torque`,
  // motors that turn it up to the force limit on that lever. Throws std::invalid_argument for a
  // lever that is not positive.
  static SimDeviceParams turning(SimDeviceParams p, double lever, bool torque = true);
};

class SimulatedDevice final : public HapticDevice, public SimulatedStylus {
 public:
  // Setup: throws std::invalid_argument for a non-positive mass or a negative friction.
  explicit SimulatedDevice(const SimDeviceParams& p = {});

  const char* name() const noexcept override { return "sim"; }
  DeviceStatus open() noexcept override;
  DeviceStatus close() noexcept override;
  const DeviceCapabilities& capabilities() const noexcept override { return p_.caps; }
  DeviceStatus position(Vec3& p) const noexcept override;
  DeviceStatus velocity(Vec3& v) const noexcept override;
  DeviceStatus buttons(std::uint32_t& mask) const noexcept override;
  // With caps.orientation the stylus's, as the hand turned it; else Unavailable.
  DeviceStatus orientation(Eigen::Quaterniond& q) const noexcept override;
  DeviceStatus angularVelocity(Vec3& w) const noexcept override;
  // Clamped at caps.max_force; a non-finite force is refused (BadValue) and the motors go to zero.
  DeviceStatus setForce(const Vec3& f) noexcept override;
  // With a turning axis: tau.z clamped at caps.max_torque (x, y: no axis); non-finite → BadValue
  // and no torque. Else Unavailable.
  DeviceStatus setTorque(const Vec3& tau) noexcept override;

  // Simulation side. Real-time safe: no allocation, no lock, no throw.
  void setHandForce(const Vec3& f) noexcept override;  // non-finite → zero
  void addMass(double kg) noexcept override;           // the hand's mass rides on the stylus
  void place(const Vec3& p, const Vec3& v) noexcept override;
  void place(const Vec3& p) noexcept { place(p, Vec3::Zero()); }
  void setButtons(std::uint32_t mask) noexcept { buttons_ = mask; }
  // Semi-implicit Euler over dt seconds; Coulomb friction is applied implicitly (it can stop the
  // stylus within a tick but never reverses it), so it is stable at any dt.
  void step(double dt) noexcept override;
  Vec3 motorForce() const noexcept override { return motor_; }
  void turn(const Eigen::Quaterniond& q) noexcept override;  // a non-unit or non-finite q is ignored
  void setHandTorque(const Vec3& tau) noexcept override;     // non-finite → zero
  void addInertia(double kg_m2) noexcept override;
  Vec3 motorTorque() const noexcept override { return Vec3(0, 0, torque_); }
  double totalMass() const noexcept { return mass_; }
  bool turnsAxis() const noexcept { return p_.yaw_inertia > 0; }

 private:
  SimDeviceParams p_;
  double mass_;
  bool open_ = false;
  Vec3 pos_ = Vec3::Zero(), vel_ = Vec3::Zero(), motor_ = Vec3::Zero(), hand_ = Vec3::Zero();
  std::uint32_t buttons_ = 0;
  Eigen::Quaterniond turned_ = Eigen::Quaterniond::Identity();
  double inertia_ = 0, yaw_ = 0, yaw_rate_ = 0, torque_ = 0, hand_torque_ = 0;  // the turning axis
  void stepYaw(double dt) noexcept;
};

}  // namespace ariadne::haptic
