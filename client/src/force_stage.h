#pragma once
// The tick's force from what the device read: the proxy held out of the walls (contact on), the
// method's guidance faded by the watchdog's gain, the one filter (finite, clamped at the
// device's limit) and the ramp back after a failing device. The client's loop and
// ariadne-replay run this same code, so a recorded session's forces come out bit for bit.
#include "ariadne/common/collision.h"
#include "ariadne/common/device_capabilities.h"
#include "ariadne/guidance/clearance.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/contact.h"

namespace ariadne::client {

using Vec3 = Eigen::Vector3d;

class ForceStage {
 public:
  // Setup: allocates. checker is the first world's and must outlive its use (setWorld replaces
  // it); field: nullptr when guidance keeps no clearance; the proxy starts at `start` (scene).
  // Throws std::invalid_argument for gains or contact parameters the device cannot render.
  void configure(const DeviceCapabilities& caps, const guidance::GuidanceGains& gains,
                 const guidance::WorkspaceMapping& mapping, bool contact, const haptic::ContactParams& params,
                 CollisionChecker& checker, const guidance::ClearanceField* field, const Vec3& start, int dim);

  struct Out {
    Vec3 qd = Vec3::Zero(), vq = Vec3::Zero();  // the device's scene position and velocity
    Vec3 q = Vec3::Zero();                      // the robot the user sees: the proxy with contact on
    Vec3 fc = Vec3::Zero();                     // contact's force, device newtons
    Vec3 f = Vec3::Zero();                      // what the device is commanded, device newtons
  };
  // One tick: p, v the device's reading (device frame), gain the watchdog's fade, damping its
  // extra damping (N·s/m), resume the ramp back in after a failure (1: none). Real-time safe: no
  // allocation, no lock, no throw; a non-finite force becomes zero, the force is clamped at the
  // device's limit.
  Out step(const Vec3& p, const Vec3& v, double dt, double gain, double damping, double resume) noexcept;

  // Real-time safe: a new window's method (nullptr: nothing to guide along).
  void replace(guidance::GuidanceMethod* method) noexcept { renderer_.replace(method); }
  // Real-time safe. SE2: the turn the window's cells are unrolled over, [lo, lo + period) on the
  // third axis, which the robot's heading is brought into before the method sees it (period 0:
  // none).
  void setHeadingRange(double lo, double period) noexcept {
    heading_lo_ = lo;
    heading_period_ = period;
  }
  // Real-time safe: a new world (its checker prepared for contact with prepareWorld()).
  void setWorld(CollisionChecker* checker, const guidance::ClearanceField* field) noexcept;
  // Real-time safe: the proxy starts again at q (scene), as after a failing device.
  void resetContact(CollisionChecker* checker, const Vec3& q) noexcept;
  // Setup, off the loop: a new world's checker made ready for contact.
  void prepareWorld(CollisionChecker& checker) const;

  bool contact() const noexcept { return contact_on_; }
  const haptic::ContactRenderer& contactRenderer() const noexcept { return contact_; }
  const guidance::GuidanceTick& lastTick() const noexcept { return renderer_.lastTick(); }

 private:
  guidance::GuidanceRenderer renderer_;
  haptic::ContactRenderer contact_;
  const guidance::WorkspaceMapping* mapping_ = nullptr;
  double max_force_ = 0;
  double heading_lo_ = 0, heading_period_ = 0;
  bool contact_on_ = false;
};

}  // namespace ariadne::client
