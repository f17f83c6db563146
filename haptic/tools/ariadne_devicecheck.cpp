// ariadne-devicecheck [--device sim|NAME | --device-plugin PATH] [--device-options TEXT]
//                     [--device-faults PLAN] [--seconds S] [--force-test] [--json FILE|-]
// Opens a device plug-in, prints its capability record, reads it at 1 kHz (on its own servo
// clock when it paces the loop, else on absolute deadlines) for S
// seconds with zero force (the loop's lateness and how long a reading takes, the orientation read
// with the position on a device that senses it), and, only with the
// user's consent (--force-test), pushes gently along each axis: 0.5 N at most, ramped up and
// down over 0.75 s, reporting how far the stylus went. Every reading is judged as the client
// judges it (docs/devices.md). Exit 0 fine, 2 bad input, 5 the device failed.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "ariadne/common/tool.h"
#include "ariadne/common/output.h"
#include "ariadne/haptic/device_loop.h"
#include "ariadne/haptic/fault_device.h"
#include "ariadne/haptic/plugin_device.h"

using namespace ariadne;
using namespace ariadne::haptic;

namespace {

// Where the summary lines go: stdout, or stderr when stdout is the JSON (--json -).
std::FILE* g_human = stdout;

// The device the check runs against: a plug-in by name or by file, with the fault injector
// around it when faults are planned.
struct Devices {
  std::unique_ptr<PluginDevice> plugin;
  std::optional<FaultInjectingDevice> faulty;
  SimulatedStylus* simulated() { return plugin->stylus(); }  // the physics to step each tick, nullptr for a real device
  HapticDevice* open(const std::string& name, const std::string& path, const std::string& options,
                     const std::string& faults) {
    const FaultPlan plan = faults.empty() ? FaultPlan{} : FaultPlan::parse(faults);
    plugin = loadDevicePlugin(name, path, options, plan);
    if (!faults.empty()) faulty.emplace(*plugin, plan);
    return faulty ? static_cast<HapticDevice*>(&*faulty) : plugin.get();
  }
};

struct Failure {
  const char* problem = nullptr;
  std::uint64_t tick = 0;
};

nlohmann::json capsJson(const DeviceCapabilities& c) {
  const auto v = [](const Vec3& x) { return nlohmann::json::array({x.x(), x.y(), x.z()}); };
  return {{"workspace_lo_m", v(c.workspace_lo)},
          {"workspace_hi_m", v(c.workspace_hi)},
          {"max_force_n", c.max_force},
          {"max_stiffness_n_per_m", c.max_stiffness},
          {"max_damping_ns_per_m", c.max_damping},
          {"max_force_rate_n_per_s", c.max_force_rate},
          {"max_speed_m_per_s", c.max_speed},
          {"rate_hz", c.rate_hz},
          {"dof_in", c.dof_in},
          {"dof_out", c.dof_out},
          {"buttons", c.buttons},
          {"orientation", c.orientation},
          {"max_torque_nm", c.max_torque}};
}

// A device that senses orientation: its reads as the client's loop makes them, each tick (a
// reading that fails is not a failing device: the client keeps the last orientation).
struct GimbalReads {
  std::uint64_t reads = 0, failed = 0;
  DeviceStatus first_failure = DeviceStatus::Ok;
  Eigen::Quaterniond last = Eigen::Quaterniond::Identity();
};

// One tick against the device: read, judge, command f (zero on a bad reading), step a simulated
// device. Real-time safe.
bool tickDevice(HapticDevice& dev, SimulatedStylus* sim, const Vec3& f, std::uint64_t tick, Failure& failed,
                LatenessHistogram& reads, Vec3* at = nullptr, GimbalReads* gimbal = nullptr) {
  Vec3 p, v;
  const auto t0 = std::chrono::steady_clock::now();
  const DeviceStatus ps = dev.position(p), vs = dev.velocity(v);
  if (gimbal && dev.capabilities().orientation) {
    Eigen::Quaterniond q;
    const DeviceStatus os = dev.orientation(q);
    ++gimbal->reads;
    if (os == DeviceStatus::Ok) {
      gimbal->last = q;
    } else if (gimbal->failed++ == 0) {
      gimbal->first_failure = os;
    }
  }
  reads.record(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count());
  if (const char* problem = readingProblem(dev.capabilities(), ps, vs, p, v)) {
    dev.setForce(Vec3::Zero());
    failed = {problem, tick};
    return false;
  }
  dev.setForce(f);
  if (sim) sim->step(1e-3);
  if (at) *at = p;
  return true;
}

// Waits for the next tick: the device's own, or one period on the timer (the force test's pace).
void nextTick(HapticDevice& dev, MonotonicClock& clock, std::int64_t& deadline) {
  if (dev.pacesLoop()) {
    dev.waitTick(5000000);
    return;
  }
  deadline += 1000000;
  clock.sleepUntil(deadline);
}

// Zero force for `seconds`, every tick read and judged.
LoopStats timeDevice(HapticDevice& dev, SimulatedStylus* sim, double seconds, Failure& failed, LatenessHistogram& reads,
                     GimbalReads& gimbal) {
  LoopStats stats;
  const auto ticks = std::uint64_t(seconds * 1000);
  if (dev.pacesLoop()) {
    runDeviceClockedLoop(
        dev, 1000000, 5000000, ticks,
        [&](std::uint64_t tick, double, double, bool ticked) {
          if (!ticked) {
            dev.setForce(Vec3::Zero());
            failed = {"stalled", tick};
            return TickResult::Stop;
          }
          return tickDevice(dev, sim, Vec3::Zero(), tick, failed, reads, nullptr, &gimbal) ? TickResult::Continue
                                                                                           : TickResult::Stop;
        },
        stats);
    return stats;
  }
  MonotonicClock clock;
  runDeadlineLoop(
      clock, 1000000, ticks,
      [&](std::uint64_t tick, double, double) {
        return tickDevice(dev, sim, Vec3::Zero(), tick, failed, reads, nullptr, &gimbal) ? TickResult::Continue
                                                                                         : TickResult::Stop;
      },
      stats);
  return stats;
}

// Per axis 0.25 s up to 0.5 N (half the device's limit at most), 0.25 s held, 0.25 s down, only
// with consent; how far the stylus went along each.
nlohmann::json forceTest(HapticDevice& dev, SimulatedStylus* sim, bool consent, std::uint64_t tick, Failure& failed,
                         LatenessHistogram& reads) {
  nlohmann::json ft{{"run", consent && !failed.problem}};
  if (consent && !failed.problem) {
    const double peak = std::min(0.5, 0.5 * dev.capabilities().max_force);
    nlohmann::json moved = nlohmann::json::array();
    MonotonicClock clock;
    std::int64_t deadline = clock.now();
    for (int a = 0; a < 3 && !failed.problem; ++a) {
      Vec3 start = Vec3::Zero(), at = Vec3::Zero();
      tickDevice(dev, sim, Vec3::Zero(), tick++, failed, reads, &start);
      for (int k = 0; k < 750 && !failed.problem; ++k) {
        const double s = k < 250 ? k / 250.0 : k < 500 ? 1.0 : (750 - k) / 250.0;
        nextTick(dev, clock, deadline);
        tickDevice(dev, sim, Vec3::Unit(a) * (peak * s), tick++, failed, reads, &at);
      }
      moved.push_back(1e3 * (at - start)[a]);
    }
    dev.setForce(Vec3::Zero());
    ft["peak_n"] = peak;
    ft["moved_mm"] = moved;
    if (!failed.problem)
      std::fprintf(g_human, "force test: %.2f N along x, y, z moved the stylus %.1f, %.1f, %.1f mm\n", peak,
                   moved[0].get<double>(), moved[1].get<double>(), moved[2].get<double>());
  } else if (!consent) {
    std::fprintf(g_human, "force test: not run (--force-test, with the stylus held lightly)\n");
  }
  ft["passed"] = ft["run"].get<bool>() && !failed.problem;
  return ft;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Ariadne device check: capabilities, 1 kHz timing and a gentle force self-test."};
  ariadne::addVersion(app, "ariadne-devicecheck");
  std::string device = "sim", plugin, options, faults, jsonPath;
  double seconds = 2;
  bool consent = false;
  auto* named = app.add_option("--device", device,
                               "the device plug-in to open by name: sim or NAME (libariadne_device_NAME.so "
                               "on ARIADNE_DEVICE_PATH or in lib/ariadne/devices)")
                    ->capture_default_str();
  app.add_option("--device-plugin", plugin, "a device plug-in's file, instead of --device NAME")->excludes(named);
  app.add_option("--device-options", options, "the plug-in's own options (sim: paced, mass=KG)");
  app.add_option("--device-faults", faults, "faults the device injects: KIND@TICK[,...] (docs/devices.md)");
  app.add_option("--seconds", seconds, "how long to read the device at 1 kHz")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  app.add_flag("--force-test", consent,
               "I hold the stylus lightly: push 0.5 N at most along each axis in turn (never without this flag)");
  app.add_option("--json", jsonPath, "write the results as JSON to FILE, or - for standard output");
  std::string level = "info";
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  if (const auto code = ariadne::parseCommandLine(app, argc, argv, "ariadne-devicecheck")) return *code;
  ariadne::startLogging(levelGiven, level);  // on stderr: stdout is the report
  if (jsonPath == "-") g_human = stderr;
  Devices devices;
  HapticDevice* dev = nullptr;
  try {
    dev = devices.open(device, plugin, options, faults);
  } catch (const std::exception& e) {  // a bad plan or option, a plug-in not found or refused
    std::cerr << "ariadne-devicecheck: " << e.what() << "\n";
    return 2;
  }
  if (const DeviceStatus s = dev->open(); s != DeviceStatus::Ok) {
    std::cerr << "ariadne-devicecheck: device " << dev->name() << " cannot be opened: " << toString(s) << "\n";
    return 5;
  }
  const DeviceCapabilities& caps = dev->capabilities();
  nlohmann::json j{{"device", dev->name()}, {"capabilities", capsJson(caps)}};
  std::fprintf(g_human,
               "device %s: workspace [%.3f %.3f %.3f] .. [%.3f %.3f %.3f] m, max force %.2f N, stiffness %.0f N/m, "
               "damping %.1f N·s/m, force rate %.0f N/s, %.0f Hz, %d/%d dof in/out, %d buttons, orientation %s\n",
               dev->name(), caps.workspace_lo.x(), caps.workspace_lo.y(), caps.workspace_lo.z(), caps.workspace_hi.x(),
               caps.workspace_hi.y(), caps.workspace_hi.z(), caps.max_force, caps.max_stiffness, caps.max_damping,
               caps.max_force_rate, caps.rate_hz, caps.dof_in, caps.dof_out, caps.buttons,
               caps.orientation ? "yes" : "no");
  std::fprintf(g_human, "plug-in %s (device ABI %u)\n", devices.plugin->path().c_str(), ARIADNE_DEVICE_ABI_VERSION);
  j["plugin"] = devices.plugin->path();

  // Timing: zero force, reading every tick on the device's clock or on absolute deadlines.
  std::fprintf(g_human, "%s\n", tryRealtime(80).line.c_str());
  Failure failed;
  LatenessHistogram reads;
  if (!devices.plugin->orientationNote().empty())
    std::fprintf(g_human, "warning: %s\n", devices.plugin->orientationNote().c_str());
  GimbalReads gimbal;
  const LoopStats stats = timeDevice(*dev, devices.simulated(), seconds, failed, reads, gimbal);
  if (caps.orientation) {
    const Eigen::Quaterniond& q = gimbal.last;
    j["orientation"] = {{"reads", gimbal.reads},
                        {"failed", gimbal.failed},
                        {"first_failure", toString(gimbal.first_failure)},
                        {"last_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
    std::fprintf(g_human, "orientation: %llu reads, %llu failed%s%s, last (x y z w) %.4f %.4f %.4f %.4f\n",
                 static_cast<unsigned long long>(gimbal.reads), static_cast<unsigned long long>(gimbal.failed),
                 gimbal.failed ? ", first " : "", gimbal.failed ? toString(gimbal.first_failure) : "", q.x(), q.y(),
                 q.z(), q.w());
  }
  j["timing"] = {{"ticks", stats.ticks},
                 {"clock", dev->pacesLoop() ? "device" : "timer"},
                 {"overruns", stats.overruns},
                 {"lateness_p50_us", stats.lateness.percentileUs(0.5)},
                 {"lateness_p99_us", stats.lateness.percentileUs(0.99)},
                 {"lateness_max_us", stats.lateness.maxUs()},
                 {"read_p50_us", reads.percentileUs(0.5)},
                 {"read_max_us", reads.maxUs()}};
  std::fprintf(g_human,
               "timing (%s clock): %llu ticks, %llu overruns, lateness p50 %.0f / p99 %.0f / max %.0f us, a reading "
               "p50 %.0f us\n",
               dev->pacesLoop() ? "the device's" : "the timer's", static_cast<unsigned long long>(stats.ticks),
               static_cast<unsigned long long>(stats.overruns), stats.lateness.percentileUs(0.5),
               stats.lateness.percentileUs(0.99), stats.lateness.maxUs(), reads.percentileUs(0.5));

  j["force_test"] = forceTest(*dev, devices.simulated(), consent, stats.ticks, failed, reads);
  j["failure"] = failed.problem ? nlohmann::json{{"problem", failed.problem}, {"tick", failed.tick}} : nlohmann::json();
  dev->close();
  if (failed.problem)
    std::cerr << "ariadne-devicecheck: device " << dev->name() << ": " << failed.problem << " at tick " << failed.tick
              << ": force zeroed\n";
  if (jsonPath == "-") {
    std::cout << j.dump(2) << "\n";
  } else if (!jsonPath.empty() && !writeReport(jsonPath, j.dump(2) + "\n")) {
    std::cerr << "ariadne-devicecheck: cannot write " << jsonPath << "\n";
    return 2;
  }
  return failed.problem ? 5 : 0;
}
