#pragma once
// What stands between any guidance method and the motors: the gains checked against the device's
// capability record, and the output filter every rendered force passes through.
#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "ariadne/common/device_capabilities.h"

namespace ariadne::guidance {

// Gains of every method, in scene units (N per metre of scene, N, N·s/m). docs/guidance.md.
struct GuidanceGains {
  // Method 3 (local channels), eqs 18–27.
  double k_g = 0.6;    // N, constant pull along the movement axis
  double k_c = 300.0;  // N/m, towards the local path
  double k_r = 600.0;  // N/m, back into the current cell
  double k_d = 2.0;    // N·s/m, damping
  // m/s: F_g and method 1's directed force fade from this speed along their way to nothing at
  // twice it (speedFade), so that the pull does not carry the hand faster than a person moves
  // (a simulated one's top speed is 0.08 m/s at the device) into a turn it cannot make.
  // +infinity: the paper's constant forces.
  double v_g = 0.08;
  // Local paths through the middles of the faces the channel's cells share, pulled taut
  // (portalPath); true: the paper's axis-aligned segments and joins (eqs 7–17), which step
  // sideways wherever the cells change size and lead along walls through small cells.
  bool paper_local_paths = false;
  // Method 1 (PRM path), eqs 5–8.
  double k_f = 300.0;    // N/m, segment attraction
  double r_f = 0.08;     // m, its influence radius
  double k_dir = 0.6;    // N, directed force along the segment (the paper's k_d of eq. 8)
  double k_t = 300.0;    // N/m, point attraction (vertices, goal snap)
  double r_t = 0.08;     // m
  double r_snap = 0.01;  // m: within this of the goal vertex every method snaps to it
  // Method 2 (attracting balls), eq. 9.
  double k_b = 0.8;    // N, constant pull towards the next ball's centre
  double k_o = 300.0;  // N/m, spring outside B_next
  // Every method: the wall penalty within a ClearanceField's reach of an obstacle.
  double k_w = 600.0;  // N/m
  // s: the penalty reads the clearance this far ahead at the speed the hand approaches the wall,
  // so a fast approach is braked before the reach (a one-sided damper of k_w·tau_w). 0: off.
  double tau_w = 0.01;
};

// Throws std::invalid_argument naming the gain that exceeds what the device can render.
void checkGains(const GuidanceGains& g, const DeviceCapabilities& caps);

// Status of one filtered output, a bit set.
enum FilterFlags : std::uint8_t {
  kFilterNone = 0,
  kFilterNonFinite = 1,  // the method produced NaN/Inf: treated as a zero target
  kFilterSaturated = 2,  // the norm was clamped at max_force
  kFilterRateLimited = 4,
  kFilterRamping = 8,  // engage ramp in progress
};

// saturate → rate limit → finite check, with a smooth engage ramp. Real-time safe: apply() does
// not allocate, lock or throw.
class ForceFilter {
 public:
  // Setup: throws std::invalid_argument for a non-positive limit or ramp time < 0.
  void configure(const DeviceCapabilities& caps, double ramp_s = 0.5);
  // Starts the engage ramp from zero (guidance starts, or the method changes).
  void engage() noexcept;
  // Filters a force for a tick of length dt seconds. Never returns NaN, never exceeds max_force,
  // never changes faster than max_force_rate.
  Eigen::Vector3d apply(const Eigen::Vector3d& force, double dt) noexcept;
  // The same with a force that bypasses the engage ramp but not the limits: contact with the
  // virtual environment, which must be felt at once however guidance is engaging.
  Eigen::Vector3d apply(const Eigen::Vector3d& force, const Eigen::Vector3d& unramped, double dt) noexcept;
  std::uint8_t lastFlags() const noexcept { return flags_; }
  const Eigen::Vector3d& last() const noexcept { return last_; }

 private:
  double max_force_ = 1, max_rate_ = 1, ramp_s_ = 0.5, since_engage_ = 0;
  Eigen::Vector3d last_ = Eigen::Vector3d::Zero();
  std::uint8_t flags_ = 0;
};

}  // namespace ariadne::guidance
