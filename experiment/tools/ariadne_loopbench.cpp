// ariadne-loopbench [SCENE.xml] [--seconds S] [--method channels] [--priority P]
// Runs the experiment's loop body (simulated device and operator, guidance, a collision check)
// in real time at 1 kHz absolute deadlines and prints its lateness as JSON on stdout.
// scripts/bench_loop.sh runs it beside cyclictest and prints the ratio.
#include <CLI/CLI.hpp>
#include <iostream>
#include <nlohmann/json.hpp>

#include "ariadne/common/tool.h"
#include "ariadne/common/error.h"
#include "ariadne/experiment/experiment.h"

int main(int argc, char** argv) {
  namespace ex = ariadne::experiment;
  CLI::App app{"Real-time 1 kHz loop benchmark: lateness of the haptic loop body at absolute deadlines."};
  ariadne::addVersion(app, "ariadne-loopbench");
  std::string scenePath = ARIADNE_SCENE_DIR "/maze2d.xml", methodWord = "channels";
  double seconds = 10;
  int priority = 80;
  app.add_option("scene", scenePath, "scene XML file")->capture_default_str();
  app.add_option("--seconds", seconds, "how long to run")->check(CLI::Range(0.1, 3600.0))->capture_default_str();
  app.add_option("--method", methodWord, "none, path, balls or channels")->capture_default_str();
  app.add_option("--priority", priority, "SCHED_FIFO priority to ask for")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  std::string level = "info";
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  if (const auto code = ariadne::parseCommandLine(app, argc, argv, "ariadne-loopbench")) return *code;
  ariadne::startLogging(levelGiven, level);  // on stderr: stdout is the report
  try {
    const auto methods = ex::parseMethods(methodWord);
    if (methods.size() != 1) throw std::invalid_argument("--method needs one method, not all");
    const ariadne::Scene scene = ariadne::loadScene(scenePath);
    ex::ExperimentConfig cfg;
    cfg.time_limit_s = seconds;
    ex::Experiment e(scene, cfg, methods);
    const auto rt = ariadne::haptic::tryRealtime(priority);
    std::cerr << "ariadne-loopbench: " << rt.line << "\n";
    ariadne::haptic::LatenessHistogram all;
    std::uint64_t ticks = 0, overruns = 0;
    int trials = 0;
    // Trial after trial (each ends at the goal) until the time is up.
    while (double(ticks) * double(cfg.period_ns) * 1e-9 < seconds) {
      e.setTimeLimit(seconds - double(ticks) * double(cfg.period_ns) * 1e-9);
      const auto r = e.run(methods[0], trials++, ex::Experiment::Time::Real);
      all.merge(r.loop.lateness);
      ticks += r.loop.ticks;
      overruns += r.loop.overruns;
    }
    nlohmann::json j{{"scene", scene.name},
                     {"method", methodWord},
                     {"trials", trials},
                     {"ticks", ticks},
                     {"overruns", overruns},
                     {"lateness_mean_us", all.meanUs()},
                     {"lateness_p50_us", all.percentileUs(0.5)},
                     {"lateness_p99_us", all.percentileUs(0.99)},
                     {"lateness_max_us", all.maxUs()},
                     {"sched_fifo", rt.fifo},
                     {"memory_locked", rt.memory_locked}};
    auto& bins = j["lateness_bins_us"] = nlohmann::json::array();  // [upper edge, count]: for plots
    all.forEachBin([&](double us, std::uint64_t n) { bins.push_back({us, n}); });
    std::cout << j.dump() << "\n";
  } catch (const std::exception& err) {
    std::cerr << "ariadne-loopbench: " << err.what() << "\n";
    return 2;
  }
  return 0;
}
