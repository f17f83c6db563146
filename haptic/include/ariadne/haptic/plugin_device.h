#pragma once
// Device plug-ins (device_plugin.h's C ABI) behind HapticDevice. A library is found by name or
// given by path, loaded with dlopen, checked (entry symbol, ABI version, table size, required
// functions, capability record) and wrapped. Setup throws DevicePluginError naming the library
// and what is wrong; the per-tick calls go straight to the plug-in's functions and add nothing
// that allocates, locks or throws.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "ariadne/haptic/device.h"
#include "ariadne/haptic/device_plugin.h"
#include "ariadne/haptic/fault_device.h"

namespace ariadne::haptic {

class DevicePluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where --device NAME looks, in order: the directories of ARIADNE_DEVICE_PATH (':'-separated),
// then <the executable's directory>/../lib/ariadne/devices (the build tree's and an install's).
std::vector<std::string> devicePluginDirs();
// A name a plug-in may have: 1 to 32 of a-z 0-9 _ -.
bool isDevicePluginName(const std::string& name) noexcept;
// The file of plug-in NAME: libariadne_device_NAME.so in the first of those directories that has
// it. Throws DevicePluginError for a name that is not [a-z0-9_-]{1,32} or a plug-in not found
// (naming every directory tried).
std::string findDevicePlugin(const std::string& name);

class PluginDevice final : public HapticDevice {
 public:
  // Setup: loads and checks the library at `path` and creates its device with `options` (the
  // plug-in's own text, "" for none). Throws DevicePluginError.
  static std::unique_ptr<PluginDevice> load(const std::string& path, const std::string& options = "");
  ~PluginDevice() override;
  PluginDevice(const PluginDevice&) = delete;
  PluginDevice& operator=(const PluginDevice&) = delete;

  const char* name() const noexcept override { return name_.c_str(); }
  DeviceStatus open() noexcept override;
  DeviceStatus close() noexcept override;
  const DeviceCapabilities& capabilities() const noexcept override { return caps_; }
  // Real-time safe on our side, as every call below: the plug-in's function, its status mapped.
  DeviceStatus position(Vec3& p) const noexcept override;
  DeviceStatus velocity(Vec3& v) const noexcept override;
  DeviceStatus buttons(std::uint32_t& mask) const noexcept override;
  DeviceStatus setForce(const Vec3& f) noexcept override;
  // Unavailable unless the capabilities say orientation; BadValue for a reading that is no
  // unit quaternion (to 1e-3), identity then.
  DeviceStatus orientation(Eigen::Quaterniond& q) const noexcept override;
  // Unavailable unless the table has angular_velocity; a non-finite reading: BadValue, zero.
  DeviceStatus angularVelocity(Vec3& w) const noexcept override;
  // Unavailable unless the capabilities have a max_torque; the plug-in never sees a non-finite
  // torque (BadValue, zero sent).
  DeviceStatus setTorque(const Vec3& tau) noexcept override;
  bool pacesLoop() const noexcept override { return paced_; }
  DeviceStatus waitTick(std::int64_t timeout_ns) noexcept override;

  // The plug-in's simulation hooks, for the simulated person (nullptr: a real device).
  SimulatedStylus* stylus() noexcept { return api_->sim ? &stylus_ : nullptr; }
  const std::string& path() const noexcept { return path_; }
  // Why a device that says it senses orientation is not read for it ("" when nothing to say).
  const std::string& orientationNote() const noexcept { return orientation_note_; }

 private:
  class Stylus final : public SimulatedStylus {
   public:
    void setHandForce(const Vec3& f) noexcept override;
    void addMass(double kg) noexcept override;
    void place(const Vec3& p, const Vec3& v) noexcept override;
    void step(double dt) noexcept override;
    Vec3 motorForce() const noexcept override;
    void turn(const Eigen::Quaterniond& q) noexcept override;  // ignored without the plug-in's sim_turn
    // Ignored (zero) without the plug-in's turning-axis hooks.
    void setHandTorque(const Vec3& tau) noexcept override;
    void addInertia(double kg_m2) noexcept override;
    Vec3 motorTorque() const noexcept override;
    const ariadne_device_sim_api* sim = nullptr;
    void (*turn_fn)(ariadne_device*, const double*) = nullptr;
    void (*hand_torque_fn)(ariadne_device*, const double*) = nullptr;
    void (*add_inertia_fn)(ariadne_device*, double) = nullptr;
    void (*motor_torque_fn)(const ariadne_device*, double*) = nullptr;
    ariadne_device* d = nullptr;
  };
  PluginDevice(void* library, const ariadne_device_api* api, std::string path);
  void readTurningAxis(const std::string& who);

  void* library_;
  const ariadne_device_api* api_;
  ariadne_device* d_ = nullptr;
  std::string path_, name_, orientation_note_;
  DeviceCapabilities caps_;
  bool paced_ = false;
  std::int32_t (*orientation_)(const ariadne_device*, double*) = nullptr;  // nullptr: the table has none
  std::int32_t (*angular_velocity_)(const ariadne_device*, double*) = nullptr;
  std::int32_t (*set_torque_)(ariadne_device*, const double*) = nullptr;
  Stylus stylus_;
};

// The plug-in a user gave by file (`path`, when not empty) or by name, loaded with `options` and
// checked against the faults planned for it: a stall needs a device that paces the loop. Setup:
// throws DevicePluginError, or std::invalid_argument for such a plan.
std::unique_ptr<PluginDevice> loadDevicePlugin(const std::string& name, const std::string& path,
                                               const std::string& options, const FaultPlan& faults);

// A status code from a plug-in as DeviceStatus; an unknown code is a Fault. Real-time safe.
DeviceStatus deviceStatusOf(std::int32_t code) noexcept;

}  // namespace ariadne::haptic
