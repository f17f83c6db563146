#pragma once
// Eigen vectors and quaternions to and from the wire's Vec3 and Quaternion (real-time safe: no
// allocation), and a method's name on the command line to its wire value.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>

#include "ariadne/common/rotation.h"

#include "ariadne/wire/ariadne.pb.h"

namespace ariadne::wire {

inline void toWire(Vec3* out, const Eigen::Vector3d& v) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}
inline Eigen::Vector3d fromWire(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

inline void toWire(Quaternion* out, const Eigen::Quaterniond& q) {
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
  out->set_w(q.w());
}
// The rotation a wire quaternion names, normalised; nullopt for one that names none
// (ariadne::unitRotation).
inline std::optional<Eigen::Quaterniond> fromWire(const Quaternion& w, double tolerance = 1e-6) {
  return unitRotation(Eigen::Quaterniond(w.w(), w.x(), w.y(), w.z()), tolerance);
}

// "none", "path", "balls", "channels". Setup: throws std::invalid_argument for anything else.
inline Method methodOf(const std::string& m) {
  if (m == "none") return METHOD_NONE;
  if (m == "path") return METHOD_PATH;
  if (m == "balls") return METHOD_BALLS;
  if (m == "channels") return METHOD_CHANNELS;
  throw std::invalid_argument("unknown method '" + m + "' (expected none, path, balls or channels)");
}

// The inverse of methodOf: the command line's name of a method ("?" for a value off the list).
inline const char* methodName(Method m) noexcept {
  switch (m) {
    case METHOD_NONE: return "none";
    case METHOD_PATH: return "path";
    case METHOD_BALLS: return "balls";
    case METHOD_CHANNELS: return "channels";
    default: return "?";
  }
}

}  // namespace ariadne::wire
