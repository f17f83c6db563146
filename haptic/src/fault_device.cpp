#include "ariadne/haptic/fault_device.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <stdexcept>

namespace ariadne::haptic {

const char* toString(DeviceFault f) noexcept {
  switch (f) {
    case DeviceFault::None: return "none";
    case DeviceFault::Fault: return "fault";
    case DeviceFault::Disconnect: return "disconnect";
    case DeviceFault::NaN: return "nan";
    case DeviceFault::OutOfRange: return "out-of-range";
    case DeviceFault::Stall: return "stall";
    case DeviceFault::Motor: return "motor";
  }
  return "?";
}

FaultPlan FaultPlan::parse(const std::string& spec) {
  FaultPlan plan;
  std::size_t at = 0;
  std::int64_t last = 0;
  while (at <= spec.size()) {
    const std::size_t end = std::min(spec.find(',', at), spec.size());
    const std::string item = spec.substr(at, end - at);
    const std::string where = "--device-faults item '" + item + "'";
    const std::size_t sign = item.find('@');
    if (sign == std::string::npos) throw std::invalid_argument(where + ": expected KIND@TICK");
    const std::string kind = item.substr(0, sign), number = item.substr(sign + 1);
    Step s;
    if (kind == "fault") s.fault = DeviceFault::Fault;
    else if (kind == "disconnect") s.fault = DeviceFault::Disconnect;
    else if (kind == "nan") s.fault = DeviceFault::NaN;
    else if (kind == "range") s.fault = DeviceFault::OutOfRange;
    else if (kind == "stall") s.fault = DeviceFault::Stall;
    else if (kind == "motor") s.fault = DeviceFault::Motor;
    else if (kind == "return") s.fault = DeviceFault::None;
    else throw std::invalid_argument(where + ": KIND is fault, disconnect, nan, range, stall, motor or return");
    char* tail = nullptr;
    errno = 0;
    const long long tick = std::strtoll(number.c_str(), &tail, 10);
    if (number.empty() || *tail != '\0' || errno == ERANGE || tick < 1)
      throw std::invalid_argument(where + ": TICK must be a whole number >= 1");
    if (tick <= last) throw std::invalid_argument(where + ": ticks must increase");
    if (plan.count == kMaxSteps) throw std::invalid_argument(where + ": at most 8 items");
    s.tick = tick;
    last = tick;
    plan.steps[std::size_t(plan.count++)] = s;
    at = end + 1;
  }
  return plan;
}

DeviceFault FaultPlan::at(std::int64_t tick) const noexcept {
  DeviceFault f = DeviceFault::None;
  for (int k = 0; k < count && steps[std::size_t(k)].tick <= tick; ++k) f = steps[std::size_t(k)].fault;
  return f;
}

bool FaultPlan::has(DeviceFault f) const noexcept {
  for (int k = 0; k < count; ++k)
    if (steps[std::size_t(k)].fault == f) return true;
  return false;
}

DeviceStatus FaultInjectingDevice::waitTick(std::int64_t timeout_ns) noexcept {
  if (!inner_.pacesLoop()) return DeviceStatus::Ok;
  now_ = plan_.at(++reads_);
  if (now_ != DeviceFault::Stall) return inner_.waitTick(timeout_ns);
  timespec wait{};  // the tick that does not come: the whole timeout passes
  wait.tv_sec = time_t(timeout_ns / 1000000000);
  wait.tv_nsec = long(timeout_ns % 1000000000);
  while (nanosleep(&wait, &wait) == -1 && errno == EINTR) {
  }
  return DeviceStatus::Stalled;
}

DeviceStatus FaultInjectingDevice::position(Vec3& p) const noexcept {
  if (!inner_.pacesLoop()) now_ = plan_.at(++reads_);
  switch (now_) {
    case DeviceFault::Fault: return DeviceStatus::Fault;
    case DeviceFault::Disconnect: return DeviceStatus::Unavailable;
    case DeviceFault::NaN: p = Vec3::Constant(std::numeric_limits<double>::quiet_NaN()); return DeviceStatus::Ok;
    case DeviceFault::OutOfRange: {
      const DeviceStatus s = inner_.position(p);
      p += Vec3::Constant(1.0);
      return s;
    }
    case DeviceFault::Stall:
    case DeviceFault::Motor:
    case DeviceFault::None: break;
  }
  return inner_.position(p);
}

DeviceStatus FaultInjectingDevice::velocity(Vec3& v) const noexcept {
  switch (now_) {
    case DeviceFault::Fault: return DeviceStatus::Fault;
    case DeviceFault::Disconnect: return DeviceStatus::Unavailable;
    case DeviceFault::NaN: v = Vec3::Constant(std::numeric_limits<double>::quiet_NaN()); return DeviceStatus::Ok;
    case DeviceFault::OutOfRange:
    case DeviceFault::Stall:
    case DeviceFault::Motor:
    case DeviceFault::None: break;
  }
  return inner_.velocity(v);
}

DeviceStatus FaultInjectingDevice::buttons(std::uint32_t& mask) const noexcept {
  if (now_ == DeviceFault::Fault) return DeviceStatus::Fault;
  if (now_ == DeviceFault::Disconnect) return DeviceStatus::Unavailable;
  return inner_.buttons(mask);
}

DeviceStatus FaultInjectingDevice::orientation(Eigen::Quaterniond& q) const noexcept {
  q.setIdentity();
  if (now_ == DeviceFault::Fault) return DeviceStatus::Fault;
  if (now_ == DeviceFault::Disconnect) return DeviceStatus::Unavailable;
  return inner_.orientation(q);
}

DeviceStatus FaultInjectingDevice::angularVelocity(Vec3& w) const noexcept {
  w.setZero();
  if (now_ == DeviceFault::Fault) return DeviceStatus::Fault;
  if (now_ == DeviceFault::Disconnect) return DeviceStatus::Unavailable;
  return inner_.angularVelocity(w);
}

DeviceStatus FaultInjectingDevice::setTorque(const Vec3& tau) noexcept {
  if (now_ == DeviceFault::Fault || now_ == DeviceFault::Disconnect || now_ == DeviceFault::Motor) {
    inner_.setTorque(Vec3::Zero());
    return now_ == DeviceFault::Disconnect ? DeviceStatus::Unavailable : DeviceStatus::Fault;
  }
  return inner_.setTorque(tau);
}

DeviceStatus FaultInjectingDevice::setForce(const Vec3& f) noexcept {
  if (now_ == DeviceFault::Fault || now_ == DeviceFault::Disconnect || now_ == DeviceFault::Motor) {
    inner_.setForce(Vec3::Zero());
    return now_ == DeviceFault::Disconnect ? DeviceStatus::Unavailable : DeviceStatus::Fault;
  }
  return inner_.setForce(f);
}

}  // namespace ariadne::haptic
