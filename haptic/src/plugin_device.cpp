#include "ariadne/haptic/plugin_device.h"

#include <dlfcn.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

#include "ariadne/common/rotation.h"

namespace ariadne::haptic {

namespace fs = std::filesystem;

DeviceStatus deviceStatusOf(std::int32_t code) noexcept {
  switch (code) {
    case ARIADNE_DEVICE_OK: return DeviceStatus::Ok;
    case ARIADNE_DEVICE_NOT_OPEN: return DeviceStatus::NotOpen;
    case ARIADNE_DEVICE_UNAVAILABLE: return DeviceStatus::Unavailable;
    case ARIADNE_DEVICE_BAD_VALUE: return DeviceStatus::BadValue;
    case ARIADNE_DEVICE_STALLED: return DeviceStatus::Stalled;
    default: return DeviceStatus::Fault;
  }
}

std::vector<std::string> devicePluginDirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("ARIADNE_DEVICE_PATH")) {
    std::string all = env;
    for (std::size_t at = 0; at <= all.size();) {
      const std::size_t end = std::min(all.find(':', at), all.size());
      if (end > at) dirs.push_back(all.substr(at, end - at));
      at = end + 1;
    }
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back((exe.parent_path().parent_path() / "lib" / "ariadne" / "devices").string());
  return dirs;
}

bool isDevicePluginName(const std::string& name) noexcept {
  return !name.empty() && name.size() <= 32 &&
         name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") == std::string::npos;
}

std::string findDevicePlugin(const std::string& name) {
  if (!isDevicePluginName(name))
    throw DevicePluginError("--device '" + name +
                            "': a device name is 1 to 32 of a-z 0-9 _ - (or give a file with "
                            "--device-plugin PATH)");
  std::string tried;
  for (const std::string& dir : devicePluginDirs()) {
    const fs::path file = fs::path(dir) / ("libariadne_device_" + name + ".so");
    std::error_code ec;
    if (fs::is_regular_file(file, ec)) return file.string();
    tried += (tried.empty() ? "" : ", ") + dir;
  }
  throw DevicePluginError("--device " + name + ": no libariadne_device_" + name + ".so in " +
                          (tried.empty() ? std::string("any directory") : tried) +
                          " (ARIADNE_DEVICE_PATH adds directories; docs/devices.md)");
}

namespace {

std::string checkedCaps(const ariadne_device_caps& c, DeviceCapabilities& out) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(c.workspace_lo[a]) || !std::isfinite(c.workspace_hi[a]) ||
        !(c.workspace_lo[a] < c.workspace_hi[a]))
      return "workspace_lo[" + std::to_string(a) + "] must be finite and below workspace_hi[" + std::to_string(a) + "]";
    out.workspace_lo[a] = c.workspace_lo[a];
    out.workspace_hi[a] = c.workspace_hi[a];
  }
  const std::array<std::pair<const char*, double>, 5> positive{{{"max_force", c.max_force},
                                                                {"max_stiffness", c.max_stiffness},
                                                                {"max_damping", c.max_damping},
                                                                {"max_force_rate", c.max_force_rate},
                                                                {"rate_hz", c.rate_hz}}};
  for (const auto& [field, v] : positive)
    if (!(v > 0) || !std::isfinite(v)) return std::string(field) + " must be a finite number > 0";
  if (!(c.rate_hz >= 100 && c.rate_hz <= 20000)) return "rate_hz must be in [100, 20000]";
  if (c.dof_in != 3 && c.dof_in != 6) return "dof_in must be 3 or 6";
  if (c.dof_out != 3 && c.dof_out != 4 && c.dof_out != 6)
    return "dof_out must be 3, 4 (a force and a turning axis's torque) or 6";
  if (c.buttons > 32) return "buttons must be at most 32";
  if (c.orientation > 1) return "orientation must be 0 or 1";
  out.max_force = c.max_force;
  out.max_stiffness = c.max_stiffness;
  out.max_damping = c.max_damping;
  out.max_force_rate = c.max_force_rate;
  out.rate_hz = c.rate_hz;
  out.dof_in = int(c.dof_in);
  out.dof_out = int(c.dof_out);
  out.buttons = int(c.buttons);
  out.orientation = c.orientation == 1;
  return {};
}

// What is wrong with a function table (empty: nothing).
std::string tableProblem(const ariadne_device_api* api) {
  if (!api)
    return "its entry refused this host (device ABI version " + std::to_string(ARIADNE_DEVICE_ABI_VERSION) + ")";
  if (api->abi_version != ARIADNE_DEVICE_ABI_VERSION)
    return "it was built for device ABI version " + std::to_string(api->abi_version) + "; this host speaks version " +
           std::to_string(ARIADNE_DEVICE_ABI_VERSION) + " (rebuild it against this Ariadne's device_plugin.h)";
  if (api->size < ARIADNE_DEVICE_API_MIN_SIZE)
    return "its function table is " + std::to_string(api->size) + " bytes, ABI version " +
           std::to_string(ARIADNE_DEVICE_ABI_VERSION) + "'s is at least " + std::to_string(ARIADNE_DEVICE_API_MIN_SIZE);
  bool named = api->name != nullptr;
  for (std::size_t i = 0; named && api->name[i]; ++i) named = i < 32 && api->name[i] > ' ' && api->name[i] < 127;
  if (!named || !api->name[0]) return "its name must be 1 to 32 printable characters";
  const std::array<std::pair<const char*, bool>, 9> required{{{"create", api->create != nullptr},
                                                              {"destroy", api->destroy != nullptr},
                                                              {"open", api->open != nullptr},
                                                              {"close", api->close != nullptr},
                                                              {"capabilities", api->capabilities != nullptr},
                                                              {"position", api->position != nullptr},
                                                              {"velocity", api->velocity != nullptr},
                                                              {"buttons", api->buttons != nullptr},
                                                              {"set_force", api->set_force != nullptr}}};
  for (const auto& [fn, there] : required)
    if (!there) return std::string("its table has no ") + fn + " function";
  if (api->sim) {
    const ariadne_device_sim_api& s = *api->sim;
    if (!s.set_hand_force || !s.add_mass || !s.place || !s.step || !s.motor_force)
      return "its simulation hooks are incomplete (set_hand_force, add_mass, place, step and motor_force)";
  }
  return {};
}

}  // namespace

std::unique_ptr<PluginDevice> PluginDevice::load(const std::string& path, const std::string& options) {
  const std::string who = "device plug-in " + path + ": ";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw DevicePluginError(who + "no such file");
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib) {
    const char* why = dlerror();
    throw DevicePluginError(who + "cannot be loaded: " + (why ? why : "dlopen failed"));
  }
  const auto fail = [&](const std::string& what) {
    dlclose(lib);
    throw DevicePluginError(who + what);
  };
  void* sym = dlsym(lib, ARIADNE_DEVICE_ENTRY);
  if (!sym) fail(std::string("has no ") + ARIADNE_DEVICE_ENTRY + " symbol: not an Ariadne device plug-in");
  ariadne_device_entry_fn entry = nullptr;
  static_assert(sizeof(entry) == sizeof(sym));
  std::memcpy(&entry, &sym, sizeof(entry));
  const ariadne_device_api* api = entry(ARIADNE_DEVICE_ABI_VERSION);
  if (const std::string problem = tableProblem(api); !problem.empty()) fail(problem);
  std::unique_ptr<PluginDevice> dev(new PluginDevice(lib, api, path));
  std::array<char, 512> error{};
  dev->d_ = api->create(options.c_str(), error.data(), error.size());
  error.back() = '\0';
  if (!dev->d_)
    throw DevicePluginError(who + "refused to start" + (error[0] ? ": " + std::string(error.data()) : std::string()));
  ariadne_device_caps c{};
  if (const std::int32_t s = api->capabilities(dev->d_, &c); s != ARIADNE_DEVICE_OK)
    throw DevicePluginError(who + "cannot say its capabilities: " + toString(deviceStatusOf(s)));
  if (const std::string problem = checkedCaps(c, dev->caps_); !problem.empty())
    throw DevicePluginError(who + "capabilities: " + problem);
  if (c.paces_loop > 1) throw DevicePluginError(who + "capabilities: paces_loop must be 0 or 1");
  if (c.paces_loop == 1 && !api->wait_tick)
    throw DevicePluginError(who + "capabilities: paces_loop is 1 but its table has no wait_tick function");
  dev->paced_ = c.paces_loop == 1;
  // A table of ABI 1's first header ends before `orientation`: its device may say it senses the
  // stylus's orientation (the flag is older than the call), but the host cannot read it.
  const bool reaches = ARIADNE_DEVICE_API_HAS(api, orientation);
  dev->orientation_ = reaches ? api->orientation : nullptr;
  if (c.orientation == 1 && reaches && !dev->orientation_)
    throw DevicePluginError(who + "capabilities: orientation is 1 but its table has no orientation function");
  if (c.orientation == 1 && !reaches) {
    dev->caps_.orientation = false;
    dev->orientation_note_ = "its table predates the orientation call: the stylus's orientation is not read";
  }
  dev->readTurningAxis(who);
  dev->stylus_.sim = api->sim;
  dev->stylus_.turn_fn = ARIADNE_DEVICE_API_HAS(api, sim_turn) ? api->sim_turn : nullptr;
  dev->stylus_.d = dev->d_;
  return dev;
}

std::unique_ptr<PluginDevice> loadDevicePlugin(const std::string& name, const std::string& path,
                                               const std::string& options, const FaultPlan& faults) {
  auto dev = PluginDevice::load(path.empty() ? findDevicePlugin(name) : path, options);
  if (faults.has(DeviceFault::Stall) && !dev->pacesLoop())
    throw std::invalid_argument("--device-faults stall@...: device " + std::string(dev->name()) +
                                " does not pace the loop (the sim device does with --device-options paced)");
  return dev;
}

// The turning axis's calls, from a table that holds them: a torque limit that is finite and
// >= 0, with set_torque for one above 0. Setup.
void PluginDevice::readTurningAxis(const std::string& who) {
  const ariadne_device_api* api = api_;
  if (!ARIADNE_DEVICE_API_HAS(api, sim_motor_torque)) return;  // an older table: no turning axis
  angular_velocity_ = api->angular_velocity;
  double nm = 0;
  if (api->max_torque) {
    if (const std::int32_t s = api->max_torque(d_, &nm); s != ARIADNE_DEVICE_OK)
      throw DevicePluginError(who + "cannot say its torque limit: " + toString(deviceStatusOf(s)));
    if (!(nm >= 0) || !std::isfinite(nm))
      throw DevicePluginError(who + "max_torque: " + std::to_string(nm) + " N·m is not a torque limit (>= 0)");
    if (nm > 0 && !api->set_torque)
      throw DevicePluginError(who + "max_torque is above 0 but its table has no set_torque function");
  }
  caps_.max_torque = nm;
  set_torque_ = nm > 0 ? api->set_torque : nullptr;
  stylus_.hand_torque_fn = api->sim_hand_torque;
  stylus_.add_inertia_fn = api->sim_add_inertia;
  stylus_.motor_torque_fn = api->sim_motor_torque;
}

PluginDevice::PluginDevice(void* library, const ariadne_device_api* api, std::string path)
    : library_(library), api_(api), path_(std::move(path)), name_(api->name) {}

PluginDevice::~PluginDevice() {
  if (d_) api_->destroy(d_);
  dlclose(library_);
}

DeviceStatus PluginDevice::open() noexcept { return deviceStatusOf(api_->open(d_)); }
DeviceStatus PluginDevice::close() noexcept { return deviceStatusOf(api_->close(d_)); }

DeviceStatus PluginDevice::position(Vec3& p) const noexcept { return deviceStatusOf(api_->position(d_, p.data())); }
DeviceStatus PluginDevice::velocity(Vec3& v) const noexcept { return deviceStatusOf(api_->velocity(d_, v.data())); }
DeviceStatus PluginDevice::buttons(std::uint32_t& mask) const noexcept {
  return deviceStatusOf(api_->buttons(d_, &mask));
}
DeviceStatus PluginDevice::setForce(const Vec3& f) noexcept {
  if (!f.allFinite()) {  // the plug-in never sees a non-finite force
    const double zero[3] = {0, 0, 0};
    api_->set_force(d_, zero);
    return DeviceStatus::BadValue;
  }
  return deviceStatusOf(api_->set_force(d_, f.data()));
}
DeviceStatus PluginDevice::orientation(Eigen::Quaterniond& q) const noexcept {
  q.setIdentity();
  if (!orientation_ || !caps_.orientation) return DeviceStatus::Unavailable;
  double x[4] = {0, 0, 0, 1};
  const DeviceStatus s = deviceStatusOf(orientation_(d_, x));
  if (s != DeviceStatus::Ok) return s;
  const auto r = unitRotation(Eigen::Quaterniond(x[3], x[0], x[1], x[2]), 1e-3);
  if (!r) return DeviceStatus::BadValue;  // not a rotation
  q = *r;
  return DeviceStatus::Ok;
}
DeviceStatus PluginDevice::angularVelocity(Vec3& w) const noexcept {
  w.setZero();
  if (!angular_velocity_) return DeviceStatus::Unavailable;
  Vec3 r = Vec3::Zero();
  const DeviceStatus s = deviceStatusOf(angular_velocity_(d_, r.data()));
  if (s != DeviceStatus::Ok) return s;
  if (!r.allFinite()) return DeviceStatus::BadValue;
  w = r;
  return DeviceStatus::Ok;
}
DeviceStatus PluginDevice::setTorque(const Vec3& tau) noexcept {
  if (!set_torque_) return DeviceStatus::Unavailable;
  if (!tau.allFinite()) {
    const double zero[3] = {0, 0, 0};
    set_torque_(d_, zero);
    return DeviceStatus::BadValue;
  }
  return deviceStatusOf(set_torque_(d_, tau.data()));
}
DeviceStatus PluginDevice::waitTick(std::int64_t timeout_ns) noexcept {
  return paced_ ? deviceStatusOf(api_->wait_tick(d_, timeout_ns)) : DeviceStatus::Ok;
}

void PluginDevice::Stylus::setHandForce(const Vec3& f) noexcept {
  const Vec3 safe = f.allFinite() ? f : Vec3::Zero();
  sim->set_hand_force(d, safe.data());
}
void PluginDevice::Stylus::addMass(double kg) noexcept {
  if (kg > 0 && std::isfinite(kg)) sim->add_mass(d, kg);
}
void PluginDevice::Stylus::place(const Vec3& p, const Vec3& v) noexcept {
  if (p.allFinite() && v.allFinite()) sim->place(d, p.data(), v.data());
}
void PluginDevice::Stylus::step(double dt) noexcept {
  if (dt > 0 && std::isfinite(dt)) sim->step(d, dt);
}
void PluginDevice::Stylus::turn(const Eigen::Quaterniond& q) noexcept {
  if (!turn_fn || !q.coeffs().allFinite()) return;
  const double x[4] = {q.x(), q.y(), q.z(), q.w()};
  turn_fn(d, x);
}
void PluginDevice::Stylus::setHandTorque(const Vec3& tau) noexcept {
  if (!hand_torque_fn) return;
  const Vec3 safe = tau.allFinite() ? tau : Vec3::Zero();
  hand_torque_fn(d, safe.data());
}
void PluginDevice::Stylus::addInertia(double kg_m2) noexcept {
  if (add_inertia_fn && kg_m2 > 0 && std::isfinite(kg_m2)) add_inertia_fn(d, kg_m2);
}
Vec3 PluginDevice::Stylus::motorTorque() const noexcept {
  Vec3 t = Vec3::Zero();
  if (motor_torque_fn) motor_torque_fn(d, t.data());
  return t.allFinite() ? t : Vec3::Zero();
}
Vec3 PluginDevice::Stylus::motorForce() const noexcept {
  Vec3 f = Vec3::Zero();
  sim->motor_force(d, f.data());
  return f.allFinite() ? f : Vec3::Zero();
}

}  // namespace ariadne::haptic
