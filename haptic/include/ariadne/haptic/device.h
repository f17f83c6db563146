#pragma once
// A haptic device in the style of CHAI3D's generic haptic device: open/close, a capability record,
// position, velocity, buttons and a force command. Every call reports failure through DeviceStatus;
// none throws, so the 1 kHz loop can call them directly.
#include <Eigen/Core>
#include <cstdint>

#include "ariadne/guidance/mapping.h"

namespace ariadne::haptic {

using Vec3 = Eigen::Vector3d;
using guidance::WorkspaceMapping;

enum class DeviceStatus : std::uint8_t {
  Ok,
  NotOpen,      // the call needs open() first
  Unavailable,  // the hardware (or its driver) is not there
  BadValue,     // a non-finite or out-of-range argument was refused
  Fault,        // the device reported an error (amplifier, encoder, ...)
};
const char* toString(DeviceStatus s) noexcept;

class HapticDevice {
 public:
  virtual ~HapticDevice() = default;
  virtual const char* name() const noexcept = 0;
  virtual DeviceStatus open() noexcept = 0;
  virtual DeviceStatus close() noexcept = 0;
  virtual const DeviceCapabilities& capabilities() const noexcept = 0;
  // Device frame, metres and metres per second.
  virtual DeviceStatus position(Vec3& p) const noexcept = 0;
  virtual DeviceStatus velocity(Vec3& v) const noexcept = 0;
  virtual DeviceStatus buttons(std::uint32_t& mask) const noexcept = 0;
  // Newtons in the device frame. Devices clamp at their own limit; Ariadne's ForceFilter has
  // already clamped and rate-limited before this call.
  virtual DeviceStatus setForce(const Vec3& f) noexcept = 0;
};

// What is wrong with a reading (nullptr: nothing): a status other than Ok (named as toString
// names it), a non-finite position or velocity ("nan"), a position further outside the
// workspace than the workspace is wide ("out-of-range"). Real-time safe.
const char* readingProblem(const DeviceCapabilities& caps, DeviceStatus position, DeviceStatus velocity, const Vec3& p,
                           const Vec3& v) noexcept;

}  // namespace ariadne::haptic
