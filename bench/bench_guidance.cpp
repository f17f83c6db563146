// Nanoseconds per guidance tick on a shipped scene, for each method, beside an empty tick (the
// clock's own cost) measured in the same run. Reports median, p99 and worst.
//   bench_guidance [SCENE.xml] [--passes N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "ariadne/guidance/safety.h"
#include "guidance_fixture.h"

using namespace ariadne;
using namespace ariadne::guidance;
using Clock = std::chrono::steady_clock;

namespace {

struct Stats {
  double median, p99, worst;
};

Stats summarise(std::vector<double>& ns) {
  std::sort(ns.begin(), ns.end());
  return {ns[ns.size() / 2], ns[static_cast<std::size_t>(ns.size() * 0.99)], ns.back()};
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene = std::string(ARIADNE_SCENE_DIR) + "/maze2d.xml";
  int passes = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--passes") && i + 1 < argc) passes = std::atoi(argv[++i]);
    else scene = argv[i];
  }
  test::GuidedScene s(scene);
  DeviceCapabilities caps;
  ForceFilter filter;
  filter.configure(caps, 0.2);
  const auto way = test::resample(s.centres, 0.00005);  // 5 cm/s at 1 kHz
  std::printf("%s: %zu cells, %zu ticks per pass, %d passes\n", s.scene.name.c_str(), s.model.size(), way.size(),
              passes);
  std::printf("%-10s %10s %10s %10s %12s\n", "method", "median ns", "p99 ns", "worst ns", "median/empty");

  auto run = [&](GuidanceMethod* m) {
    std::vector<double> ns;
    ns.reserve(way.size() * passes);
    double sink = 0;
    for (int p = 0; p < passes; ++p) {
      if (m) m->reset();
      Eigen::Vector3d prev = way.front();
      for (const auto& q : way) {
        const Eigen::Vector3d v = (q - prev) * 1000.0;
        const auto t0 = Clock::now();
        const Eigen::Vector3d f = m ? filter.apply(m->tick(q, v).force, 1e-3) : v;
        const auto t1 = Clock::now();
        sink += f.x();
        ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
        prev = q;
      }
    }
    if (sink == 12345.678) std::puts("");  // keep the work
    return summarise(ns);
  };
  const Stats empty = run(nullptr);
  std::printf("%-10s %10.0f %10.0f %10.0f %12s\n", "empty", empty.median, empty.p99, empty.worst, "1.0");
  GuidanceMethod* methods[] = {&s.path, &s.balls, &s.channels};
  for (GuidanceMethod* m : methods) {
    const Stats st = run(m);
    std::printf("%-10s %10.0f %10.0f %10.0f %12.1f\n", m->name(), st.median, st.p99, st.worst,
                st.median / empty.median);
  }
  return 0;
}
