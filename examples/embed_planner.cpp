// Embed the planner: plan a scene with the Kautham planner and read what it found.
//   embed_planner SCENE.xml
// Exit 0 with a channel, 3 without one, 2 for a scene that cannot be read.
#include <cstdio>
#include <exception>

#include "ariadne/common/error.h"
#include "ariadne/common/scene.h"
#include "ariadne/planner/planner.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: embed_planner SCENE.xml\n");
    return 2;
  }
  try {
    const ariadne::Scene scene = ariadne::loadScene(argv[1]);
    ariadne::planner::KauthamPlanner planner(scene);
    if (planner.solve() != ariadne::planner::PlanStatus::Solved) {
      std::fprintf(stderr, "%s: no channel: %s\n", scene.name.c_str(), planner.message().c_str());
      return 3;
    }
    const auto& stats = planner.stats();
    std::printf("%s: %zu cells, harmonic function over %zu unknowns, channel of %zu cells, %.1f ms\n",
                scene.name.c_str(), planner.decomposition().leafCount(), stats.hf_unknowns, planner.channel().size(),
                stats.plan_ms);
    // The channel descends the harmonic function from the init cell to the goal cell.
    for (std::size_t k = 0; k < planner.channel().size(); k += std::max<std::size_t>(1, planner.channel().size() / 5)) {
      const ariadne::Cell c = planner.cell(planner.channel()[k]);
      std::printf("  cell %4zu at (%.3f, %.3f, %.3f), size %.4f m, potential %.4f\n", k, c.centre.x(), c.centre.y(),
                  c.centre.z(), c.size.maxCoeff(), c.potential);
    }
    return 0;
  } catch (const ariadne::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embed_planner: %s\n", e.what());
    return 1;
  }
}
