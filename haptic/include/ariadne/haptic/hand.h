#pragma once
// The simulated person's hand on the simulated device, one tick at a time, and the contact
// episodes a report counts: the same for the Table 1 experiment and the split system's client.
#include <cstdint>

#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/sim_device.h"

namespace ariadne::haptic {

// Contact episodes of the robot with the obstacles: an episode starts at the first colliding tick
// and ends once the robot has been free for `gap_s`, so a grazing contact that flickers counts
// once. Real-time safe: no allocation, no lock, no throw.
class ContactEpisodes {
 public:
  explicit ContactEpisodes(double gap_s = 0.05) noexcept : gap_s_(gap_s) {}
  // Advances by a tick of dt seconds; true when this tick starts a new episode.
  bool update(bool colliding, double dt) noexcept;
  int count() const noexcept { return count_; }
  bool inContact() const noexcept { return in_contact_; }

 private:
  double gap_s_, free_for_ = 0;
  bool in_contact_ = false;
  int count_ = 0;
};

// One tick of the simulated hand: the operator's force on the stylus, from the stylus state p, v
// (device frame), the force the motors push with and where the person sees the robot (`seen`,
// device frame: the stylus itself, or the contact proxy held at a wall), then the device's step
// over dt. Real-time safe: no allocation, no lock, no throw.
void stepSimulatedHand(SimulatedStylus& device, SimulatedOperator& person, const Vec3& p, const Vec3& v, bool colliding,
                       double dt, const Vec3& seen) noexcept;

}  // namespace ariadne::haptic
