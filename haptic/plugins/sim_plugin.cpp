// The simulated device (SimulatedDevice) as a device plug-in: what `--device sim` loads, through
// the same C ABI (device_plugin.h) as a vendor's device, so that the system tests run that path.
// Options (--device-options): "paced" (the device clocks the loop at 1 kHz, as OpenHaptics'
// scheduler does), "mass=KG" (the stylus's apparent mass), "gimbal" (a rotational axis: the
// device senses the orientation the simulated hand turns it to) and "turning[=LEVER_M]" (a
// motor-driven turning axis about the stylus's z, the point mass's figures on a lever of 0.02 m
// or LEVER_M; with "no-torque" the axis has no motor), comma-separated.
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>

#include "ariadne/haptic/device_plugin.h"
#include "ariadne/haptic/sim_device.h"

namespace {

using ariadne::haptic::DeviceStatus;
using ariadne::haptic::SimDeviceParams;
using ariadne::haptic::SimulatedDevice;
using ariadne::haptic::Vec3;

struct SimPlugin {
  explicit SimPlugin(const SimDeviceParams& p) : device(p) {}
  SimulatedDevice device;
  bool paced = false;
  std::int64_t next_ns = 0;  // paced: the next servo tick, CLOCK_MONOTONIC
};

SimPlugin* self(ariadne_device* d) { return reinterpret_cast<SimPlugin*>(d); }
const SimPlugin* self(const ariadne_device* d) { return reinterpret_cast<const SimPlugin*>(d); }
std::int32_t code(DeviceStatus s) { return std::int32_t(s); }
Vec3 vec(const double v[3]) { return Vec3(v[0], v[1], v[2]); }
void out(const Vec3& v, double o[3]) {
  for (int a = 0; a < 3; ++a) o[a] = v[a];
}

// "paced", "mass=KG", comma-separated; false with the reason in `error`.
bool parseOptions(const std::string& text, SimDeviceParams& p, bool& paced, char* error, std::size_t size) {
  double turning = 0;  // the turning axis's lever, m (0: none)
  bool torque = true;  // whether motors drive it
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, end - at);
    at = end + 1;
    if (item == "paced") {
      paced = true;
    } else if (item == "gimbal") {
      p.caps.orientation = true;
    } else if (item == "turning") {
      turning = 0.02;
    } else if (item == "no-torque") {
      torque = false;
    } else if (item.rfind("turning=", 0) == 0) {
      char* stop = nullptr;
      turning = std::strtod(item.c_str() + 8, &stop);
      if (stop == item.c_str() + 8 || *stop != '\0' || !(turning > 0 && turning < 1)) {
        std::snprintf(error, size, "option '%s': the turning axis's lever must be a number of m in (0, 1)",
                      item.c_str());
        return false;
      }
    } else if (item.rfind("mass=", 0) == 0) {
      char* stop = nullptr;
      const double kg = std::strtod(item.c_str() + 5, &stop);
      if (stop == item.c_str() + 5 || *stop != '\0' || !(kg > 0 && kg < 10)) {
        std::snprintf(error, size, "option '%s': mass must be a number of kg in (0, 10)", item.c_str());
        return false;
      }
      p.mass = kg;
    } else {
      std::snprintf(error, size,
                    "unknown option '%s' (sim knows: paced, mass=KG, gimbal, turning[=LEVER_M], no-torque)",
                    item.c_str());
      return false;
    }
  }
  if (!torque && !(turning > 0)) {
    std::snprintf(error, size, "option 'no-torque': only with 'turning' (a turning axis without a motor)");
    return false;
  }
  if (turning > 0) p = SimDeviceParams::turning(p, turning, torque);  // after mass=, whose figures it takes
  return true;
}

ariadne_device* create(const char* options, char* error, std::size_t size) {
  SimDeviceParams p;
  bool paced = false;
  if (!parseOptions(options ? options : "", p, paced, error, size)) return nullptr;
  auto* s = new (std::nothrow) SimPlugin(p);
  if (!s) {
    std::snprintf(error, size, "out of memory");
    return nullptr;
  }
  s->paced = paced;
  return reinterpret_cast<ariadne_device*>(s);
}
void destroy(ariadne_device* d) { delete self(d); }
std::int32_t simOpen(ariadne_device* d) { return code(self(d)->device.open()); }
std::int32_t simClose(ariadne_device* d) { return code(self(d)->device.close()); }
std::int32_t capabilities(const ariadne_device* d, ariadne_device_caps* c) {
  const ariadne::DeviceCapabilities& k = self(d)->device.capabilities();
  out(k.workspace_lo, c->workspace_lo);
  out(k.workspace_hi, c->workspace_hi);
  c->max_force = k.max_force;
  c->max_stiffness = k.max_stiffness;
  c->max_damping = k.max_damping;
  c->max_force_rate = k.max_force_rate;
  c->rate_hz = k.rate_hz;
  c->dof_in = std::uint32_t(k.dof_in);
  c->dof_out = std::uint32_t(k.dof_out);
  c->buttons = std::uint32_t(k.buttons);
  c->orientation = k.orientation ? 1 : 0;
  c->paces_loop = self(d)->paced ? 1 : 0;
  return ARIADNE_DEVICE_OK;
}
std::int32_t position(const ariadne_device* d, double p[3]) {
  Vec3 v;
  const DeviceStatus s = self(d)->device.position(v);
  out(v, p);
  return code(s);
}
std::int32_t velocity(const ariadne_device* d, double v[3]) {
  Vec3 w;
  const DeviceStatus s = self(d)->device.velocity(w);
  out(w, v);
  return code(s);
}
std::int32_t buttons(const ariadne_device* d, std::uint32_t* mask) { return code(self(d)->device.buttons(*mask)); }
std::int32_t setForce(ariadne_device* d, const double f[3]) { return code(self(d)->device.setForce(vec(f))); }
std::int32_t orientation(const ariadne_device* d, double q[4]) {
  Eigen::Quaterniond r;
  const DeviceStatus s = self(d)->device.orientation(r);
  q[0] = r.x(), q[1] = r.y(), q[2] = r.z(), q[3] = r.w();
  return code(s);
}
std::int32_t maxTorque(const ariadne_device* d, double* nm) {
  *nm = self(d)->device.capabilities().max_torque;
  return ARIADNE_DEVICE_OK;
}
std::int32_t angularVelocity(const ariadne_device* d, double w[3]) {
  Vec3 r;
  const DeviceStatus s = self(d)->device.angularVelocity(r);
  out(r, w);
  return code(s);
}
std::int32_t setTorque(ariadne_device* d, const double t[3]) { return code(self(d)->device.setTorque(vec(t))); }
void handTorque(ariadne_device* d, const double t[3]) { self(d)->device.setHandTorque(vec(t)); }
void addInertia(ariadne_device* d, double kg_m2) { self(d)->device.addInertia(kg_m2); }
void motorTorque(const ariadne_device* d, double t[3]) { out(self(d)->device.motorTorque(), t); }
void turn(ariadne_device* d, const double q[4]) { self(d)->device.turn(Eigen::Quaterniond(q[3], q[0], q[1], q[2])); }

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}
// Paced: a 1 kHz servo clock of its own, keeping its phase when a tick is taken late.
std::int32_t waitTick(ariadne_device* d, std::int64_t /*timeout_ns*/) {
  SimPlugin& s = *self(d);
  const std::int64_t period = 1000000, now = monotonicNs();
  if (s.next_ns == 0) s.next_ns = now + period;
  while (s.next_ns <= now - period) s.next_ns += period;
  timespec at{};
  at.tv_sec = time_t(s.next_ns / 1000000000);
  at.tv_nsec = long(s.next_ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
  }
  s.next_ns += period;
  return ARIADNE_DEVICE_OK;
}

void setHandForce(ariadne_device* d, const double f[3]) { self(d)->device.setHandForce(vec(f)); }
void addMass(ariadne_device* d, double kg) { self(d)->device.addMass(kg); }
void place(ariadne_device* d, const double p[3], const double v[3]) { self(d)->device.place(vec(p), vec(v)); }
void step(ariadne_device* d, double dt) { self(d)->device.step(dt); }
void motorForce(const ariadne_device* d, double f[3]) { out(self(d)->device.motorForce(), f); }

const ariadne_device_sim_api kSim{setHandForce, addMass, place, step, motorForce};
const ariadne_device_api kApi{ARIADNE_DEVICE_ABI_VERSION,
                              sizeof(ariadne_device_api),
                              "sim",
                              create,
                              destroy,
                              simOpen,
                              simClose,
                              capabilities,
                              position,
                              velocity,
                              buttons,
                              setForce,
                              waitTick,
                              &kSim,
                              orientation,
                              turn,
                              maxTorque,
                              angularVelocity,
                              setTorque,
                              handTorque,
                              addInertia,
                              motorTorque};

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the ABI's entry symbol
extern "C" __attribute__((visibility("default"))) const ariadne_device_api* ariadne_device_plugin(
    std::uint32_t host_abi_version) {
  return host_abi_version == ARIADNE_DEVICE_ABI_VERSION ? &kApi : nullptr;
}
