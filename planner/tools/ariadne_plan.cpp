// ariadne-plan SCENE.xml [--goal x y [z]] [--json FILE|-] [--svg FILE]
// Exit codes: 0 channel found, 3 no free channel, 2 bad input (with file, line and problem).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <sstream>
#include <fstream>
#include <iostream>

#include "ariadne/common/tool.h"
#include "ariadne/kautham/problem.h"
#include "ariadne/common/error.h"
#include "ariadne/common/output.h"
#include "ariadne/common/scene.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/report.h"

namespace {

constexpr int kExitNoChannel = 3;
constexpr int kExitBadInput = 2;

// "2-D", "3-D", "SE2" or "SE3 slice at roll pitch yaw", for the summary line.
std::string spaceLabel(const ariadne::Scene& s) {
  if (s.topology() == ariadne::Space::SE3) {
    std::ostringstream o;
    o << "SE3 slice at " << s.init_rpy.x() << " " << s.init_rpy.y() << " " << s.init_rpy.z();
    return o.str();
  }
  return s.topology() == ariadne::Space::SE2 ? "SE2" : std::to_string(s.dim) + "-D";
}

// What --goal's numbers are, for its error.
std::string goalSpace(const ariadne::Scene& s) {
  if (s.topology() == ariadne::Space::SE2) return "an SE2 scene (x y θ)";
  if (s.topology() == ariadne::Space::SE3) return "an SE3 scene (x y z: the slice's translations)";
  return "a " + std::to_string(s.dim) + "-D scene";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Plan a scene with the Kautham planner: cells, harmonic function, solution channel."};
  ariadne::addVersion(app, "ariadne-plan");
  std::string scenePath, jsonPath, svgPath;
  std::vector<double> goal;
  std::vector<std::string> models;
  app.add_option("scene", scenePath, "scene XML file, or a Kautham problem (<Problem>)")->required();
  app.add_option("--models", models, ariadne::kautham::kModelsHelp);
  app.add_option("--goal", goal, "goal configuration (2 numbers in 2-D, 3 in 3-D, x y θ in SE2)")->expected(2, 3);
  std::vector<double> orientation;
  app.add_option("--orientation", orientation, "SE3: plan the slice at this roll pitch yaw (radians) instead of init's")
      ->expected(3);
  app.add_option("--json", jsonPath, "write the JSON summary to FILE, or - for standard output");
  app.add_option("--svg", svgPath, "write a picture of the cells and the channel");
  std::string refine;
  app.add_option("--refine", refine,
                 "full (every undecided cell split to max-depth), channel (refined where the channel runs) or auto "
                 "(channel in 3-D, full in 2-D); default: the scene's <planner refine>, else auto (docs/planner.md)")
      ->check(CLI::IsMember({"full", "channel", "auto"}));
  int maxDepth = 0;
  app.add_option("--max-depth", maxDepth, "the tree's depth instead of the scene's <planner max-depth>")
      ->check(CLI::Range(1, 30));
  bool progress = false;
  app.add_flag("--progress", progress, "say on stderr when planning starts (the default when stderr is a terminal)");
  std::string level = "warn";
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  if (const auto code = ariadne::parseCommandLine(app, argc, argv, "ariadne-plan", true)) return *code;

  ariadne::startLogging(levelGiven, level);  // on stderr: stdout is the summary or the JSON
  progress = progress || isatty(STDERR_FILENO);
  // With --json -, stdout is the JSON document; the human summary goes to stderr.
  std::ostream& human = jsonPath == "-" ? std::cerr : std::cout;
  try {
    ariadne::Scene scene = ariadne::kautham::loadAnyScene(scenePath, models);
    for (const std::string& w : scene.warnings) std::cerr << "warning: " << w << "\n";
    if (!refine.empty())
      scene.planner.refine = refine == "channel" ? ariadne::Refinement::Channel
                             : refine == "auto"  ? ariadne::Refinement::Auto
                                                 : ariadne::Refinement::Full;
    if (maxDepth > 0) {
      if (maxDepth > ariadne::maxSupportedDepth(scene.dim))
        throw ariadne::InputError("--max-depth", 0,
                                  "a " + std::to_string(scene.dim) +
                                      "-D tree that deep would not fit in memory (at most " +
                                      std::to_string(ariadne::maxSupportedDepth(scene.dim)) + ")");
      scene.planner.max_depth = maxDepth;
      scene.planner.min_depth = std::min(scene.planner.min_depth, maxDepth);
      if (scene.planner.obstacle_depth > maxDepth) scene.planner.obstacle_depth = -1;
      if (scene.planner.coarse_depth > maxDepth) scene.planner.coarse_depth = -1;
    }
    if (!orientation.empty()) {
      if (scene.topology() != ariadne::Space::SE3)
        throw ariadne::InputError("--orientation", 0,
                                  "only an SE3 scene is planned at an orientation (this one is " +
                                      std::string(ariadne::toString(scene.topology())) + ")");
      scene.init_rpy = Eigen::Vector3d(orientation[0], orientation[1], orientation[2]);
      if (!scene.init_rpy.allFinite()) throw ariadne::InputError("--orientation", 0, "roll pitch yaw must be finite");
    }
    if (!goal.empty()) {
      if (static_cast<int>(goal.size()) != scene.dim)
        throw ariadne::InputError("--goal", 0,
                                  "expected " + std::to_string(scene.dim) + " numbers for " + goalSpace(scene) +
                                      ", got " + std::to_string(goal.size()));
      for (int a = 0; a < scene.dim; ++a) scene.goal[a] = goal[a];
      if (!scene.goal.allFinite()) throw ariadne::InputError("--goal", 0, "the goal must be finite");
    }
    if (scene.topology() == ariadne::Space::SE3 && !scene.goal_rpy.isApprox(scene.init_rpy))
      std::cerr << "warning: " << scene.file << ": the goal's orientation differs from the slice's; the plan is "
                << "the slice's translations (docs/scenes.md)\n";
    // A deep plan takes seconds (hole3d at max-depth 8: 7 s): say so before it starts.
    if (progress)
      std::cerr << "planning " << scene.name << " (" << spaceLabel(scene) << ", max-depth " << scene.planner.max_depth
                << ") ...\n";
    ariadne::planner::KauthamPlanner planner(scene);
    const auto status = planner.solve();
    if (status == ariadne::planner::PlanStatus::InvalidQuery || status == ariadne::planner::PlanStatus::TooManyCells) {
      std::cerr << ariadne::InputError(scene.file, scene.query_line, planner.message()).what() << "\n";
      return kExitBadInput;
    }
    const auto& st = planner.stats();
    human << scene.name << " (" << spaceLabel(scene) << ", max-depth " << scene.planner.max_depth << "): " << st.cells
          << " cells (" << st.cells_free << " free, " << st.cells_mixed << " mixed, " << st.cells_obstacle
          << " obstacle), " << st.collision_checks << " collision checks, harmonic function " << scene.planner.hf_method
          << " over " << st.hf_unknowns << " cells, planned in " << st.plan_ms << " ms";
    if (ariadne::refinesAlongChannel(scene))
      human << " (refined along the channel in " << st.refine_rounds << " rounds; " << st.cells_capped
            << " cells left undecided)";
    human << "\n";
    if (status == ariadne::planner::PlanStatus::Solved)
      human << "channel: " << planner.channel().size() << " cells from init to goal\n";
    else human << "no channel: " << planner.message() << "\n";
    if (st.stalled_cells > 0)
      human << "warning: " << st.stalled_cells << " cells connected to the goal have no lower neighbour\n";
    if (!jsonPath.empty() && !ariadne::writeReport(jsonPath, ariadne::planner::planJson(planner).dump(2) + "\n")) {
      std::cerr << "ariadne-plan: cannot write " << jsonPath << "\n";
      return kExitBadInput;
    }
    if (!svgPath.empty() && !ariadne::writeReport(svgPath, ariadne::planner::planSvg(planner))) {
      std::cerr << "ariadne-plan: cannot write " << svgPath << "\n";
      return kExitBadInput;
    }
    return status == ariadne::planner::PlanStatus::Solved ? 0 : kExitNoChannel;
  } catch (const ariadne::InputError& e) {
    std::cerr << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << scenePath << ": " << e.what() << "\n";
    return kExitBadInput;
  }
}
