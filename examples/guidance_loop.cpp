// Your own 1 kHz loop around Ariadne's guidance: plan, install local channels on the planner's
// cells, and render the guiding force each tick through the renderer (saturate, rate limit,
// finite check). The "hand" here is the simplest one: it moves the stylus at F / b, so whatever
// reaches the goal is the guidance alone.
//   guidance_loop SCENE.xml [--real-time]
// Without --real-time the loop runs in simulated time, as fast as the CPU allows; with it, each
// tick waits for its absolute 1 ms deadline. Exit 0 at the goal, 3 if 60 s pass first.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <thread>

#include "ariadne/common/error.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"

namespace g = ariadne::guidance;

int main(int argc, char** argv) {
  if (argc < 2 || (argc == 3 && std::strcmp(argv[2], "--real-time") != 0) || argc > 3) {
    std::fprintf(stderr, "usage: guidance_loop SCENE.xml [--real-time]\n");
    return 2;
  }
  const bool realTime = argc == 3;
  try {
    // Setup: everything that allocates or throws happens here, before the loop.
    const ariadne::Scene scene = ariadne::loadScene(argv[1]);
    ariadne::requireTranslation(scene, "this example");  // it guides translations
    ariadne::planner::KauthamPlanner planner(scene);
    if (planner.solve() != ariadne::planner::PlanStatus::Solved) {
      std::fprintf(stderr, "%s: no channel: %s\n", scene.name.c_str(), planner.message().c_str());
      return 3;
    }
    const g::CellModel model = ariadne::planner::makeCellModel(planner);
    const ariadne::DeviceCapabilities caps;  // an Omni-like device's limits
    const g::WorkspaceMapping mapping = g::WorkspaceMapping::fit(scene.lo, scene.hi, scene.dim, caps);
    const g::GuidanceGains gains = g::gainsInScene(g::GuidanceGains{}, mapping);  // felt as the defaults
    g::ChannelGuidance channels;
    channels.install(&model, gains);
    g::GuidanceRenderer renderer;
    renderer.configure(caps, gains, 0.5, mapping);
    renderer.select(&channels);

    // The loop: no allocation, no lock, nothing that throws.
    constexpr double dt = 1e-3, admittance = 1.0 / 8.0;  // m/s per N at the stylus
    const double tolerance = 0.01 * g::sceneExtent(scene.lo, scene.hi, scene.dim);
    g::Vec3 p = mapping.toDevice(scene.init), v = g::Vec3::Zero();
    auto deadline = std::chrono::steady_clock::now();
    for (long tick = 0; tick < 60000; ++tick) {
      const g::Vec3 q = mapping.toScene(p);
      if (g::sceneNorm(q - planner.goal(), scene.dim) <= tolerance) {
        std::printf("%s: at the goal after %.3f s, %llu cell changes\n", scene.name.c_str(), double(tick) * dt,
                    static_cast<unsigned long long>(channels.transitions()));
        return 0;
      }
      const g::Vec3 f = mapping.forceToDevice(renderer.render(q, mapping.velocityToScene(v), dt));
      v = admittance * f;
      p += v * dt;
      if (realTime) std::this_thread::sleep_until(deadline += std::chrono::milliseconds(1));
    }
    std::fprintf(stderr, "%s: not at the goal after 60 s\n", scene.name.c_str());
    return 3;
  } catch (const ariadne::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "guidance_loop: %s\n", e.what());
    return 1;
  }
}
