#pragma once
// What a haptic device can do, in its own units: the record the client sends at the handshake,
// the server fits its workspace mapping to, and the guidance checks its gains and filter against.
#include <Eigen/Core>

namespace ariadne {

// CHAI3D-like capability record of a haptic device, in its own units (m, N, N/m, N·s/m).
struct DeviceCapabilities {
  Eigen::Vector3d workspace_lo = Eigen::Vector3d(-0.08, -0.06, -0.035);  // Phantom Omni-like
  Eigen::Vector3d workspace_hi = Eigen::Vector3d(0.08, 0.06, 0.035);
  double max_force = 3.3;         // N, continuous-safe peak
  double max_stiffness = 800.0;   // N/m a spring may have
  double max_damping = 8.0;       // N·s/m
  double max_force_rate = 300.0;  // N/s: limit on how fast the force may change
  double max_speed = 0.5;         // m/s: the fastest a hand is expected to move it (windows are sized for it at first)
  double rate_hz = 1000.0;        // the servo rate the device is made for
  int dof_in = 3, dof_out = 3;    // sensed and actuated degrees of freedom
  int buttons = 2;
  bool orientation = false;  // the device senses the stylus's orientation
  double max_torque = 0.0;   // N·m the motors turn the stylus about its z with (0: no torque output)
};

}  // namespace ariadne
