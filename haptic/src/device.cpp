#include <cmath>
#include <stdexcept>

#include "ariadne/haptic/device.h"

namespace ariadne::haptic {

const char* toString(DeviceStatus s) noexcept {
  switch (s) {
    case DeviceStatus::Ok: return "ok";
    case DeviceStatus::NotOpen: return "not open";
    case DeviceStatus::Unavailable: return "unavailable";
    case DeviceStatus::BadValue: return "bad value";
    case DeviceStatus::Fault: return "fault";
    case DeviceStatus::Stalled: return "stalled";
  }
  return "?";
}

const char* readingProblem(const DeviceCapabilities& caps, DeviceStatus position, DeviceStatus velocity, const Vec3& p,
                           const Vec3& v) noexcept {
  if (position != DeviceStatus::Ok) return toString(position);
  if (velocity != DeviceStatus::Ok) return toString(velocity);
  if (!p.allFinite() || !v.allFinite()) return "nan";
  const Vec3 span = caps.workspace_hi - caps.workspace_lo;
  if ((p.array() < (caps.workspace_lo - span).array()).any() || (p.array() > (caps.workspace_hi + span).array()).any())
    return "out-of-range";
  return nullptr;
}

}  // namespace ariadne::haptic
