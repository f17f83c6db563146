#pragma once
// A device with a turning axis read and driven as the three axes SE2 guidance measures
// (guidance/heading.h): the stylus's x and y, and the arc its yaw sweeps at the end of a lever
// (device metres). A force's third part is a push at the lever's end, rendered as the torque it
// makes. The hand's side is the same: the simulated person pushes on three such axes.
#include "ariadne/haptic/device.h"
#include "ariadne/haptic/operator.h"

namespace ariadne::haptic {

class TurningAxes {
 public:
  // Setup: throws std::invalid_argument for a lever that is not positive.
  explicit TurningAxes(double lever);
  double lever() const noexcept { return lever_; }
  // The yaw read now is the arc's zero. Real-time safe.
  void reset(const HapticDevice& device) noexcept;
  // (x, y, lever·ψ) and their rates, ψ the yaw turned since reset() and unwrapped across reads (a
  // stylus may turn more than once round). The worst status of the reads; a device that senses
  // no orientation leaves the arc at 0. Real-time safe: no allocation, no lock, no throw.
  DeviceStatus read(const HapticDevice& device, Vec3& p, Vec3& v) noexcept;
  // The same with p and v already read: sets their third axis only.
  DeviceStatus readTurn(const HapticDevice& device, Vec3& p, Vec3& v) noexcept;
  // (f.x, f.y, 0) as the force, (0, 0, lever·f.z) as the torque. Non-finite: zero force and
  // torque. The force's status, or the torque's when that one failed. Real-time safe.
  DeviceStatus write(HapticDevice& device, const Vec3& f) noexcept;
  // The motors' force and torque as three axes. Real-time safe.
  Vec3 felt(const SimulatedStylus& stylus) const noexcept;

 private:
  double lever_;
  double zero_ = 0, last_ = 0, turned_ = 0;  // radians
};

// The heading shown where the device renders no torque, as an arc: where a spring of k (device
// N/m, the channel's) would settle the turn under the force's third part f_arc, at most
// max_force / k ahead of `arc`. Real-time safe.
double shownArc(double arc, double f_arc, double k, double max_force) noexcept;

// stepSimulatedHand on three such axes: the person's force on them (p, v, seen as read), then
// the device's step. Real-time safe: no allocation, no lock, no throw.
void stepSimulatedTurningHand(SimulatedStylus& device, SimulatedOperator& person, const TurningAxes& axes,
                              const Vec3& p, const Vec3& v, bool colliding, double dt, const Vec3& seen) noexcept;

}  // namespace ariadne::haptic
