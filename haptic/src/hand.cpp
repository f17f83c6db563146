#include "ariadne/haptic/hand.h"

namespace ariadne::haptic {

bool ContactEpisodes::update(bool colliding, double dt) noexcept {
  if (colliding) {
    const bool starts = !in_contact_;
    count_ += starts;
    in_contact_ = true;
    free_for_ = 0;
    return starts;
  }
  if (in_contact_ && (free_for_ += dt) >= gap_s_) in_contact_ = false;
  return false;
}

void stepSimulatedHand(SimulatedStylus& device, SimulatedOperator& person, const Vec3& p, const Vec3& v, bool colliding,
                       double dt, const Vec3& seen) noexcept {
  device.setHandForce(person.handForce(dt, p, v, device.motorForce(), colliding, seen));
  device.step(dt);
}

}  // namespace ariadne::haptic
