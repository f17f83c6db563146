// ariadne-replay RECORD [--scene FILE] [--models DIR] [--tolerance N] [--json FILE|-]
// Runs a session recorded with `ariadne-client --record` again through the same force stage and
// compares every tick's force with the one the device was sent (docs/record.md). Exit codes:
// 0 every force matches, 3 some do not, 2 bad input (not a record, truncated, another scene or
// build), 1 a runtime failure.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>

#include "ariadne/client/replay.h"
#include "ariadne/common/error.h"
#include "ariadne/common/tool.h"
#include "ariadne/kautham/problem.h"

int main(int argc, char** argv) {
  CLI::App app{"Ariadne replay: a recorded client session run again through the guidance, its forces compared."};
  ariadne::addVersion(app, "ariadne-replay");
  std::string record, jsonPath, level = "info";
  ariadne::client::ReplayOptions o;
  app.add_option("record", record, "the file ariadne-client --record wrote")->required();
  app.add_option("--scene", o.scene_file, "the scene file (default: the one the record names)");
  app.add_option("--models", o.model_dirs, ariadne::kautham::kModelsHelp);
  app.add_option("--tolerance", o.tolerance_n, "newtons a force may differ by in any component and match")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--json", jsonPath, "write the result as JSON to FILE, or - for standard output");
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  if (const auto code = ariadne::parseCommandLine(app, argc, argv, "ariadne-replay", true)) return *code;
  ariadne::startLogging(levelGiven, level);
  ariadne::client::ReplayResult r;
  try {
    r = ariadne::client::replaySession(record, o);
  } catch (const ariadne::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << record << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  std::ostream& human = jsonPath == "-" ? std::cerr : std::cout;
  human << r.scene << ": " << r.ticks << " ticks replayed (" << r.compared << " forces compared, " << r.fault_ticks
        << " with the device failing), " << r.windows << " windows, " << r.worlds << " worlds\n";
  if (r.passed()) human << "every force matches (largest difference " << r.max_difference_n << " N)\n";
  else if (r.compared == 0) human << "FAILED: the record holds no tick whose force was computed\n";
  else
    human << "FAILED: " << r.mismatched << " forces differ; the first at tick " << r.first_mismatch_tick
          << ": recorded (" << r.first_recorded.transpose() << ") N, replayed (" << r.first_replayed.transpose()
          << ") N\n";
  if (!jsonPath.empty()) {
    const std::string text = r.toJson().dump(2) + "\n";
    if (jsonPath == "-") {
      std::cout << text;
    } else if (!(std::ofstream(jsonPath) << text)) {
      std::cerr << "error: cannot write " << jsonPath << "\n";
      return 1;
    }
  }
  return r.passed() ? 0 : 3;
}
