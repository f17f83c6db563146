// ariadne-devicecheck [--device sim] [--device-faults PLAN] [--seconds S] [--force-test] [--json FILE|-]
// Opens a device, prints its capability record, reads it at 1 kHz on absolute deadlines for S
// seconds with zero force (the loop's lateness and how long a reading takes), and, only with the
// user's consent (--force-test), pushes gently along each axis: 0.5 N at most, ramped up and
// down over 0.75 s, reporting how far the stylus went. Every reading is judged as the client
// judges it (docs/devices.md). Exit 0 fine, 2 bad input, 5 the device failed.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "ariadne/common/output.h"
#include "ariadne/haptic/fault_device.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/haptic/sim_device.h"

using namespace ariadne;
using namespace ariadne::haptic;

namespace {

// The device the check runs against: the built-in ones by name (all simulated, so far).
struct Devices {
  SimulatedDevice sim;
  std::optional<FaultInjectingDevice> faulty;
  SimulatedDevice* simulated() { return &sim; }  // the physics to step each tick, nullptr for a real device
  HapticDevice* open(const std::string& name, const std::string& faults) {
    if (name != "sim") throw std::invalid_argument("--device: unknown device '" + name + "' (built in: sim)");
    if (!faults.empty()) faulty.emplace(sim, FaultPlan::parse(faults));
    return faulty ? static_cast<HapticDevice*>(&*faulty) : &sim;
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
          {"max_speed_m_per_s", c.max_speed}};
}

// One tick against the device: read, judge, command f (zero on a bad reading), step a simulated
// device. Real-time safe.
bool tickDevice(HapticDevice& dev, SimulatedDevice* sim, const Vec3& f, std::uint64_t tick, Failure& failed,
                LatenessHistogram& reads, Vec3* at = nullptr) {
  Vec3 p, v;
  const auto t0 = std::chrono::steady_clock::now();
  const DeviceStatus ps = dev.position(p), vs = dev.velocity(v);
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Ariadne device check: capabilities, 1 kHz timing and a gentle force self-test."};
  std::string device = "sim", faults, jsonPath;
  double seconds = 2;
  bool forceTest = false;
  app.add_option("--device", device, "the device to open (built in: sim)")->capture_default_str();
  app.add_option("--device-faults", faults, "faults the simulated device injects: KIND@TICK[,...] (docs/devices.md)");
  app.add_option("--seconds", seconds, "how long to read the device at 1 kHz")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  app.add_flag("--force-test", forceTest,
               "I hold the stylus lightly: push 0.5 N at most along each axis in turn (never without this flag)");
  app.add_option("--json", jsonPath, "write the results as JSON to FILE, or - for standard output");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "ariadne-devicecheck: " << e.what() << "\n";
    return 2;
  }
  Devices devices;
  HapticDevice* dev = nullptr;
  try {
    dev = devices.open(device, faults);
  } catch (const std::invalid_argument& e) {
    std::cerr << "ariadne-devicecheck: " << e.what() << "\n";
    return 2;
  }
  if (const DeviceStatus s = dev->open(); s != DeviceStatus::Ok) {
    std::cerr << "ariadne-devicecheck: device " << dev->name() << " cannot be opened: " << toString(s) << "\n";
    return 5;
  }
  const DeviceCapabilities& caps = dev->capabilities();
  nlohmann::json j{{"device", dev->name()}, {"capabilities", capsJson(caps)}};
  std::printf(
      "device %s: workspace [%.3f %.3f %.3f] .. [%.3f %.3f %.3f] m, max force %.2f N, stiffness %.0f N/m, "
      "damping %.1f N·s/m, force rate %.0f N/s\n",
      dev->name(), caps.workspace_lo.x(), caps.workspace_lo.y(), caps.workspace_lo.z(), caps.workspace_hi.x(),
      caps.workspace_hi.y(), caps.workspace_hi.z(), caps.max_force, caps.max_stiffness, caps.max_damping,
      caps.max_force_rate);

  // Timing: zero force, reading every tick on absolute deadlines.
  std::printf("%s\n", tryRealtime(80).line.c_str());
  Failure failed;
  LatenessHistogram reads;
  MonotonicClock clock;
  LoopStats stats;
  runDeadlineLoop(
      clock, 1000000, std::uint64_t(seconds * 1000),
      [&](std::uint64_t tick, double, double) {
        return tickDevice(*dev, devices.simulated(), Vec3::Zero(), tick, failed, reads) ? TickResult::Continue
                                                                                        : TickResult::Stop;
      },
      stats);
  j["timing"] = {{"ticks", stats.ticks},
                 {"overruns", stats.overruns},
                 {"lateness_p50_us", stats.lateness.percentileUs(0.5)},
                 {"lateness_p99_us", stats.lateness.percentileUs(0.99)},
                 {"lateness_max_us", stats.lateness.maxUs()},
                 {"read_p50_us", reads.percentileUs(0.5)},
                 {"read_max_us", reads.maxUs()}};
  std::printf("timing: %llu ticks, %llu overruns, lateness p50 %.0f / p99 %.0f / max %.0f us, a reading p50 %.0f us\n",
              static_cast<unsigned long long>(stats.ticks), static_cast<unsigned long long>(stats.overruns),
              stats.lateness.percentileUs(0.5), stats.lateness.percentileUs(0.99), stats.lateness.maxUs(),
              reads.percentileUs(0.5));

  // The force test: per axis 0.25 s up to 0.5 N, 0.25 s held, 0.25 s down, only with consent.
  nlohmann::json ft{{"run", forceTest && !failed.problem}};
  if (forceTest && !failed.problem) {
    const double peak = std::min(0.5, 0.5 * caps.max_force);
    nlohmann::json moved = nlohmann::json::array();
    std::uint64_t tick = stats.ticks;
    for (int a = 0; a < 3 && !failed.problem; ++a) {
      Vec3 start = Vec3::Zero(), at = Vec3::Zero();
      tickDevice(*dev, devices.simulated(), Vec3::Zero(), tick++, failed, reads, &start);
      for (int k = 0; k < 750 && !failed.problem; ++k) {
        const double s = k < 250 ? k / 250.0 : k < 500 ? 1.0 : (750 - k) / 250.0;
        tickDevice(*dev, devices.simulated(), Vec3::Unit(a) * (peak * s), tick++, failed, reads, &at);
        clock.sleepUntil(clock.now() + 1000000);
      }
      moved.push_back(1e3 * (at - start)[a]);
    }
    dev->setForce(Vec3::Zero());
    ft["peak_n"] = peak;
    ft["moved_mm"] = moved;
    if (!failed.problem)
      std::printf("force test: %.2f N along x, y, z moved the stylus %.1f, %.1f, %.1f mm\n", peak,
                  moved[0].get<double>(), moved[1].get<double>(), moved[2].get<double>());
  } else if (!forceTest) {
    std::printf("force test: not run (--force-test, with the stylus held lightly)\n");
  }
  ft["passed"] = ft["run"].get<bool>() && !failed.problem;
  j["force_test"] = ft;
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
