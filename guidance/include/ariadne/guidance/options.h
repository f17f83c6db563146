#pragma once
// The command-line options of how guidance keeps clearance, shared by ariadne-client and
// ariadne-experiment so both spell them the same.
#include <string>

namespace CLI {
class App;
}

namespace ariadne::guidance {

struct ClearanceOptions {
  double wall_reach = 0.5;             // robot radii; 0: no clearance field
  std::string local_paths = "portal";  // portal or paper
  bool paperLocalPaths() const { return local_paths == "paper"; }
};

// Adds --wall-reach and --local-paths, writing into `o` (its values are the defaults shown).
void addClearanceOptions(CLI::App& app, ClearanceOptions& o);

}  // namespace ariadne::guidance
