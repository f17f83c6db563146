#include "ariadne/guidance/options.h"

#include <CLI/CLI.hpp>

namespace ariadne::guidance {

void addClearanceOptions(CLI::App& app, ClearanceOptions& o) {
  app.add_option("--wall-reach", o.wall_reach,
                 "guidance keeps clearance: within this many robot radii of an obstacle no guiding force "
                 "points into it and a wall penalty pushes back (0: off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--local-paths", o.local_paths,
                 "local channels' paths: portal (through the middles of the shared faces) or paper "
                 "(the paper's axis-aligned segments and joins)")
      ->check(CLI::IsMember({"portal", "paper"}))
      ->capture_default_str();
}

}  // namespace ariadne::guidance
