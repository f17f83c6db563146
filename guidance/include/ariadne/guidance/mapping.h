#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "ariadne/guidance/method.h"
#include "ariadne/guidance/safety.h"

namespace ariadne::guidance {

using Vec3 = Eigen::Vector3d;

// Length over the scene's axes (z is not one in 2-D). Written out: Eigen's dynamic head() on a
// fixed vector trips GCC 12's array-bounds warning. Real-time safe.
inline double sceneNorm(const Vec3& v, int dim) noexcept { return dim == 2 ? std::hypot(v.x(), v.y()) : v.norm(); }
// Largest extent of the box [lo, hi] over the scene's axes.
inline double sceneExtent(const Vec3& lo, const Vec3& hi, int dim) noexcept {
  const Vec3 d = hi - lo;
  return dim == 2 ? std::max(d.x(), d.y()) : d.maxCoeff();
}

// Device workspace ↔ scene bounds: q = offset + scale·p, a uniform scale so that shapes are not
// distorted. Forces reach the hand as force_scale·F_scene newtons; a scene stiffness k (N per scene
// metre) is felt as k·scale·force_scale N/m. In 2-D scenes the device's z is not mapped (q.z is the
// scene's height) and no force is sent along it.
struct WorkspaceMapping {
  int dim = 3;
  double scale = 1.0;          // scene metres per device metre
  double force_scale = 1.0;    // device newtons per scene newton
  Vec3 offset = Vec3::Zero();  // scene point at the device origin
  double height = 0.0;         // q.z in 2-D

  // The largest uniform scale that fits the scene bounds [lo, hi] into the workspace with the
  // two centres together. Throws std::invalid_argument for an empty box or workspace.
  static WorkspaceMapping fit(const Vec3& lo, const Vec3& hi, int dim, const DeviceCapabilities& caps,
                              double force_scale = 1.0);

  // Real-time safe (pure arithmetic).
  Vec3 toScene(const Vec3& p) const noexcept;
  Vec3 velocityToScene(const Vec3& v) const noexcept;
  Vec3 toDevice(const Vec3& q) const noexcept;
  Vec3 forceToDevice(const Vec3& f) const noexcept;
  ForceParts forceToDevice(const ForceParts& p) const noexcept;  // each part
};

// Gains in scene units whose feel at the hand equals `device_gains` read in device units
// (N/m, N·s/m, N): stiffness and damping divide by scale·force_scale, constant forces by
// force_scale. Radii are geometry in the scene and stay as they are.
GuidanceGains gainsInScene(const GuidanceGains& device_gains, const WorkspaceMapping& m);
// What the hand feels of scene-unit gains; checkGains(feltGains(g, m), caps) is the device check.
GuidanceGains feltGains(const GuidanceGains& scene_gains, const WorkspaceMapping& m);

}  // namespace ariadne::guidance
