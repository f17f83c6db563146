// ariadne-experiment SCENE.xml --method none|path|balls|channels|all --trials N --seed S
//                    [--json FILE|-] [--svg FILE] [--time-limit S] [--goal-tolerance M]
// The Table 1 experiment with the simulated operator (docs/experiment.md). Exit codes: 0 done,
// 3 nothing to guide along (no channel or PRM path), 2 bad input (with file, line and problem).
#include <CLI/CLI.hpp>
#include <fstream>
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "ariadne/common/tool.h"
#include "ariadne/kautham/problem.h"
#include "ariadne/guidance/options.h"
#include "ariadne/common/error.h"
#include "ariadne/common/output.h"
#include "ariadne/experiment/experiment.h"

namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitNothingToGuide = 3;

// What the trials guide in the scene's space, and what the simulated person sees of it.
void describeSpace(std::ostream& human, const ariadne::Scene& scene, const ariadne::experiment::ExperimentConfig& cfg,
                   const ariadne::experiment::Experiment& e) {
  if (scene.topology() == ariadne::Space::SE3) {
    const Eigen::Vector3d& o = scene.init_rpy;
    human << "space SE3: the hand holds init's orientation (" << o.x() << " " << o.y() << " " << o.z()
          << "), the slice the planner plans; translations are guided\n";
    if (!scene.goal_rpy.isApprox(scene.init_rpy))
      std::cerr << "warning: the goal's orientation differs from init's; the trials end at the goal's position, "
                   "at init's orientation\n";
  }
  if (scene.topology() == ariadne::Space::SE2)
    human << "space SE2: the stylus's yaw turns the robot, "
          << (cfg.torque ? "guided by a torque" : "to the heading shown (no torque)") << "; the heading measured as "
          << "the arc at the robot's swing of " << ariadne::robotSwing(scene) << " m, unrolled from " << e.headingCut()
          << " rad\n";
  if (!e.op().routeFound())
    human << "warning: the operator's view finds no route through " << scene.name
          << "; the simulated person follows the felt force, or aims straight at the goal when none is felt\n";
}

// Every method's trials in turn, with a progress line when asked.
void runTrials(ariadne::experiment::Experiment& e, const std::vector<ariadne::experiment::Method>& methods, int trials,
               bool progress, std::vector<std::vector<ariadne::experiment::TrialResult>>& all,
               std::vector<ariadne::experiment::MethodSummary>& rows) {
  namespace ex = ariadne::experiment;
  for (ex::Method m : methods) {
    std::vector<ex::TrialResult> rs;
    for (int k = 0; k < trials; ++k) {
      if (progress) std::fprintf(stderr, "\r%s: trial %d of %d   ", ex::toString(m), k + 1, trials);
      rs.push_back(e.run(m, k));
    }
    if (progress) std::fprintf(stderr, "\r%-40s\r", "");
    rows.push_back(ex::summarize(m, rs));
    all.push_back(std::move(rs));
  }
}

}  // namespace

int main(int argc, char** argv) {
  namespace ex = ariadne::experiment;
  CLI::App app{"Run the Table 1 guidance experiment with a simulated operator on a simulated device."};
  ariadne::addVersion(app, "ariadne-experiment");
  std::string scenePath, methodWord = "all", jsonPath, svgPath;
  int trials = 20;
  std::uint64_t seed = 1;
  ex::ExperimentConfig cfg;
  std::vector<std::string> models;
  app.add_option("scene", scenePath, "scene XML file, or a Kautham problem (<Problem>)")->required();
  app.add_option("--models", models, ariadne::kautham::kModelsHelp);
  app.add_option("--method", methodWord, "none, path, balls, channels or all")->capture_default_str();
  app.add_option("--trials", trials, "trials per method")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--seed", seed, "seed of the operator's motor noise")->capture_default_str();
  app.add_option("--json", jsonPath, "write the results as JSON to FILE, or - for standard output");
  app.add_option("--svg", svgPath, "draw the user paths over the cells and the channel");
  std::string tracePath;
  app.add_option("--trace", tracePath,
                 "write every trial's logged samples (30.3 Hz) as CSV to FILE: method, trial, time, position, "
                 "force, guidance state");
  cfg.time_limit_s = 0;
  app.add_option("--time-limit", cfg.time_limit_s,
                 "seconds of simulated time a trial may take (0: 60 s, or three times the simulated "
                 "person's own time on a longer route)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  ariadne::guidance::ClearanceOptions clearance;
  ariadne::guidance::addClearanceOptions(app, clearance);
  std::string operatorFile;
  std::string contact = "on";
  app.add_option("--contact", contact,
                 "contact forces from the obstacles: on (a proxy keeps the robot out of them) or "
                 "off (the papers' condition: obstacles are only counted)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  std::string torque = "on";
  app.add_option("--torque", torque,
                 "SE2: the device's turning axis renders the guidance's turn as a torque (on), or renders none "
                 "and the simulated person is shown the heading to turn to (off)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--operator", operatorFile, "YAML file of simulated-operator parameters (docs/experiment.md)");
  app.add_option("--goal-tolerance", cfg.goal_tolerance,
                 "goal reached within this many scene metres (0: 1 % of the scene)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  bool progress = false;
  app.add_flag("--progress", progress, "a progress line on stderr (the default when stderr is a terminal)");
  std::string level = "info";
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  if (const auto code = ariadne::parseCommandLine(app, argc, argv, "ariadne-experiment", true)) return *code;
  ariadne::startLogging(levelGiven, level);  // on stderr: stdout is the table or the JSON
  progress = progress || isatty(STDERR_FILENO);
  std::ostream& human = jsonPath == "-" ? std::cerr : std::cout;
  std::vector<ex::Method> methods;
  try {
    methods = ex::parseMethods(methodWord);
  } catch (const std::invalid_argument& e) {
    std::cerr << "ariadne-experiment: --method: " << e.what() << "\n";
    return kExitBadInput;
  }
  cfg.seed = seed;
  cfg.contact = contact == "on";
  cfg.torque = torque == "on";
  cfg.wall_reach = clearance.wall_reach;
  cfg.felt_gains.paper_local_paths = clearance.paperLocalPaths();
  try {
    if (!operatorFile.empty()) cfg.op = ariadne::haptic::OperatorParams::load(operatorFile, cfg.op);
    const ariadne::Scene scene = ariadne::kautham::loadAnyScene(scenePath, models);
    for (const std::string& w : scene.warnings) std::cerr << "warning: " << w << "\n";
    std::unique_ptr<ex::Experiment> e;
    try {
      e = std::make_unique<ex::Experiment>(scene, cfg, methods);
    } catch (const std::runtime_error& err) {
      if (dynamic_cast<const ariadne::InputError*>(&err)) throw;
      std::cerr << "ariadne-experiment: " << err.what() << "\n";
      return kExitNothingToGuide;
    }
    human << scene.name << ": " << trials << " trials per method, seed " << seed << ", device scale "
          << e->mapping().scale << " scene m per device m, goal within " << e->goalTolerance() << " m\n";
    describeSpace(human, scene, cfg, *e);
    std::vector<std::vector<ex::TrialResult>> all;
    std::vector<ex::MethodSummary> rows;
    runTrials(*e, methods, trials, progress, all, rows);
    human << "\n" << ex::resultsTable(rows);
    if (!jsonPath.empty() && !ariadne::writeReport(jsonPath, ex::resultsJson(*e, rows, all).dump(2) + "\n")) {
      std::cerr << "ariadne-experiment: cannot write " << jsonPath << "\n";
      return kExitBadInput;
    }
    if (!tracePath.empty() && !ariadne::writeReport(tracePath, ex::traceCsv(all, cfg.log_rate_hz))) {
      std::cerr << "ariadne-experiment: cannot write " << tracePath << "\n";
      return kExitBadInput;
    }
    if (!svgPath.empty() && !ariadne::writeReport(svgPath, ex::resultsSvg(*e, methods, all))) {
      std::cerr << "ariadne-experiment: cannot write " << svgPath << "\n";
      return kExitBadInput;
    }
  } catch (const ariadne::InputError& err) {
    std::cerr << err.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& err) {
    std::cerr << "ariadne-experiment: " << err.what() << "\n";
    return kExitBadInput;
  }
  return 0;
}
