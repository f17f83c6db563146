#pragma once
// A device that fails on schedule, for tests and drills: every call goes to the device it wraps
// until a planned fault is due, from then on the fault is what the loop sees, until a planned
// return. Its clock is the loop's: each tick is one waitTick() of a device that paces the loop,
// else one position() read.
//   "fault@3000"                  the amplifier faults at the 3000th read (DeviceStatus::Fault)
//   "disconnect@2000,return@4000" unplugged at 2000 (Unavailable), back at 4000
//   "nan@1500"                    the encoders read NaN (the device says Ok: it lies)
//   "range@1500"                  positions a metre outside the workspace (Ok, and wrong)
//   "motor@1500"                  the amplifier faults with the encoders still reading well:
//                                 only setForce() says Fault
//   "stall@1500,return@1600"      the servo clock of a device that paces the loop stops: each
//                                 waitTick() sleeps its whole timeout and says Stalled
#include <array>
#include <cstdint>
#include <string>

#include "ariadne/haptic/device.h"

namespace ariadne::haptic {

enum class DeviceFault : std::uint8_t { None, Fault, Disconnect, NaN, OutOfRange, Stall, Motor };
// "none", "fault", "disconnect", "nan", "out-of-range", "stall", "motor"
const char* toString(DeviceFault f) noexcept;

struct FaultPlan {
  struct Step {
    std::int64_t tick = 0;  // from this read on (the first read is 1)
    DeviceFault fault = DeviceFault::None;
  };
  static constexpr int kMaxSteps = 8;
  std::array<Step, kMaxSteps> steps{};
  int count = 0;
  // Setup: "KIND@TICK[,KIND@TICK...]" with KIND fault, disconnect, nan, range, stall, motor or return, ticks
  // increasing. Throws std::invalid_argument naming the item that is wrong.
  static FaultPlan parse(const std::string& spec);
  // Real-time safe: what is planned for that read.
  DeviceFault at(std::int64_t tick) const noexcept;
  bool has(DeviceFault f) const noexcept;
};

class FaultInjectingDevice final : public HapticDevice {
 public:
  FaultInjectingDevice(HapticDevice& inner, const FaultPlan& plan) : inner_(inner), plan_(plan) {}

  const char* name() const noexcept override { return "fault-injection"; }
  DeviceStatus open() noexcept override { return inner_.open(); }
  DeviceStatus close() noexcept override { return inner_.close(); }
  const DeviceCapabilities& capabilities() const noexcept override { return inner_.capabilities(); }
  // Real-time safe, as every call here: no allocation, no lock, no throw.
  DeviceStatus position(Vec3& p) const noexcept override;
  DeviceStatus velocity(Vec3& v) const noexcept override;
  DeviceStatus buttons(std::uint32_t& mask) const noexcept override;
  // The wrapped device's; Fault or Unavailable while one of those is planned.
  DeviceStatus orientation(Eigen::Quaterniond& q) const noexcept override;
  DeviceStatus angularVelocity(Vec3& w) const noexcept override;
  // A faulted or unplugged device takes no force or torque: its motors are off (the wrapped one
  // gets zero).
  DeviceStatus setForce(const Vec3& f) noexcept override;
  DeviceStatus setTorque(const Vec3& tau) noexcept override;
  bool pacesLoop() const noexcept override { return inner_.pacesLoop(); }
  // Sleeps (the whole timeout) only in a planned stall, which is what it imitates.
  DeviceStatus waitTick(std::int64_t timeout_ns) noexcept override;

  DeviceFault current() const noexcept { return now_; }

 private:
  HapticDevice& inner_;
  FaultPlan plan_;
  mutable std::int64_t reads_ = 0;  // position() calls: the device's own tick
  mutable DeviceFault now_ = DeviceFault::None;
};

}  // namespace ariadne::haptic
