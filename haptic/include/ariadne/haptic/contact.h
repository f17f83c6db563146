#pragma once
// Contact with the virtual environment: a proxy (god-object) robot that follows the device but
// stays on the free side of the obstacles' surfaces, and the spring–damper between proxy and
// device that the hand feels as the wall. The proxy moves by conservative advancement (a step
// never longer than a clearance the checker certifies, so no obstacle thinner than a step is
// jumped: the certificates are collision checks of the robot grown by a ladder of radii, which
// allocate nothing once prepared) and slides along the surfaces it meets (the motion into each
// contact normal, found by probing around the proxy, is removed). A passivity observer watches
// the energy the contact gives the hand and damps what it returns beyond what it took. docs/guidance.md has the energy
// argument.
#include <cstdint>

#include "ariadne/common/collision.h"
#include "ariadne/common/device_capabilities.h"
#include "ariadne/guidance/mapping.h"

namespace ariadne::haptic {

using Vec3 = Eigen::Vector3d;

struct ContactParams {
  double stiffness = 600.0;  // device N/m between proxy and device; at most the device's max_stiffness
  double damping = 3.0;      // device N·s/m on the velocity beyond the proxy, while in contact
  double skin = 0.05;        // the proxy keeps up to this share of the robot's radius off every surface
};

// What a contact tick did, for tests and reports.
enum class ContactState : std::uint8_t {
  Free,      // the proxy is where the device is
  Touching,  // a surface holds the proxy back: the device is beyond it
};

class ContactRenderer {
 public:
  // Setup: `robot_radius` in scene metres (the smallest half-extent of the robot's box) sets the
  // skin. Throws std::invalid_argument for a stiffness or damping the device cannot render, or a
  // non-positive radius.
  void configure(const DeviceCapabilities& caps, const guidance::WorkspaceMapping& mapping, double robot_radius,
                 const ContactParams& p = {});
  // Setup, for every checker this renderer will be given (the world thread's too): prepares the
  // grown robots of the radius ladder in it, so that ticks against it allocate nothing.
  void prepare(CollisionChecker& checker) const;
  // Setup or a new world: the checker to query (prepared) (the caller's, one per thread; may change at any
  // tick with setWorld) and the proxy placed at q (scene). A q inside an obstacle is allowed: the
  // proxy then follows the device until both are free (nothing to push against from inside).
  void reset(CollisionChecker* checker, const Vec3& q) noexcept;
  // Real-time safe: a new collision world (moved obstacles); the proxy stays where it is, and if
  // an obstacle moved into it, it follows the device until free, as after reset().
  void setWorld(CollisionChecker* checker) noexcept;

  // One tick: moves the proxy towards the device's scene position q and returns the contact
  // force on the device, device frame (N). Real-time safe: no allocation, no lock, no throw; a
  // non-finite q or v leaves the proxy and gives zero force.
  Vec3 update(const Vec3& q, const Vec3& v_device, double dt) noexcept;

  ContactState state() const noexcept { return state_; }
  const Vec3& proxy() const noexcept { return proxy_; }  // scene
  double depth() const noexcept { return depth_; }       // scene metres the device is beyond the proxy
  // The passivity observer: energy the contact has given the hand since the episode began (J;
  // negative while it holds what the hand pushed in). Damped back to at most 0.
  double observedEnergy() const noexcept { return energy_; }
  std::uint64_t distanceQueries() const noexcept { return queries_; }

 private:
  double certify(const Vec3& q, double need) noexcept;  // a certified lower bound on the clearance
  Vec3 normalAt(const Vec3& q) noexcept;
  bool advance(const Vec3& target) noexcept;  // false when a surface stopped it
  void move(const Vec3& target) noexcept;

  CollisionChecker* checker_ = nullptr;
  guidance::WorkspaceMapping map_;
  DeviceCapabilities caps_;
  ContactParams p_;
  int dim_ = 3;
  double skin_ = 1e-4;  // scene metres
  static constexpr int kLadder = 12;
  double ladder_[kLadder] = {};  // certificate radii, skin/4 doubling
  static constexpr int kMaxProbes = 32;
  Vec3 probes_[kMaxProbes];  // unit directions normalAt() looks along
  int probe_count_ = 0;
  Vec3 proxy_ = Vec3::Zero();
  Vec3 last_proxy_device_ = Vec3::Zero();
  bool inside_ = false;  // the proxy is in an obstacle: it follows the device until free
  bool have_last_ = false;
  // A lower bound on the clearance at the proxy: the last query's value less how far the proxy
  // has moved since, so that free space costs no query while the proxy is far from everything.
  double clear_lb_ = 0;
  ContactState state_ = ContactState::Free;
  double depth_ = 0, energy_ = 0;
  std::uint64_t queries_ = 0;
};

}  // namespace ariadne::haptic
