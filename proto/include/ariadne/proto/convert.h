#pragma once
// Eigen vectors to and from the wire's Vec3. Real-time safe (no allocation).
#include <Eigen/Core>

#include "ariadne.pb.h"

namespace ariadne::wire {

inline void toWire(Vec3* out, const Eigen::Vector3d& v) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}
inline Eigen::Vector3d fromWire(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace ariadne::wire
