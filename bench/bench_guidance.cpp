// Nanoseconds per guidance tick on a shipped scene, for each method, beside an empty tick (the
// clock's own cost) measured in the same run; then a method tick with the clearance it keeps,
// and the contact tick (the proxy) along the way and with the device pushed aside into the
// walls. Reports median, p99 and worst.
//   bench_guidance [SCENE.xml] [--passes N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>

#include <memory>

#include "ariadne/common/tool.h"
#include "ariadne/guidance/clearance.h"
#include "ariadne/guidance/safety.h"
#include "ariadne/haptic/contact.h"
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
  CLI::App app{"Nanoseconds per guidance tick of each method, beside an empty tick, along the channel"};
  ariadne::addVersion(app, "bench_guidance");
  app.add_option("scene", scene, "scene XML file")->capture_default_str();
  app.add_option("--passes", passes, "passes along the way")->check(CLI::Range(1, 1000))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::unique_ptr<test::GuidedScene> planned;
  try {
    planned = std::make_unique<test::GuidedScene>(scene);
  } catch (const std::exception& e) {  // a scene that cannot be read or planned
    std::fprintf(stderr, "bench_guidance: %s\n", e.what());
    return 2;
  }
  test::GuidedScene& s = *planned;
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
  // The renderer's clearance step on top of the channels' tick.
  CollisionChecker checker(s.scene);
  const ClearanceField field = guidanceClearance(checker);
  {
    std::vector<double> ns;
    double sink = 0;
    for (int p = 0; p < passes; ++p) {
      s.channels.reset();
      Eigen::Vector3d prev = way.front();
      for (const auto& q : way) {
        const Eigen::Vector3d v = (q - prev) * 1000.0;
        const auto t0 = Clock::now();
        const auto t = s.channels.tick(q, v);
        const Eigen::Vector3d f = filter.apply(
            keepClearance(field, q, t.force, s.gains.k_w, t.aim, Eigen::Vector3d::Zero(), 0.0, t.aim_on_line), 1e-3);
        const auto t1 = Clock::now();
        sink += f.x();
        ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
        prev = q;
      }
    }
    if (sink == 12345.678) std::puts("");
    const Stats st = summarise(ns);
    std::printf("%-10s %10.0f %10.0f %10.0f %12.1f\n", "channels+clearance", st.median, st.p99, st.worst,
                st.median / empty.median);
  }
  // The contact tick: the device along the way, then pushed aside by 1.5 robot radii (into a
  // wall wherever one is that near), with the proxy following.
  const double radius = checker.robotRadius(s.scene.dim);
  for (double aside : {0.0, 1.5 * radius}) {
    haptic::ContactRenderer contact;
    guidance::WorkspaceMapping unit;
    unit.dim = s.scene.dim;
    contact.configure(caps, unit, radius);
    contact.prepare(checker);
    std::vector<double> ns, touching_ns;
    int touching = 0;
    double sink = 0;
    for (int p = 0; p < passes; ++p) {
      contact.reset(&checker, way.front());
      Eigen::Vector3d prev = way.front();
      for (const auto& q : way) {
        const Eigen::Vector3d d = q + Eigen::Vector3d(aside, 0, 0);
        const Eigen::Vector3d v = (d - prev) * 1000.0;
        const auto t0 = Clock::now();
        const Eigen::Vector3d f = contact.update(d, v, 1e-3);
        const auto t1 = Clock::now();
        sink += f.x();
        const bool touches = contact.state() == haptic::ContactState::Touching;
        touching += touches;
        ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
        if (touches) touching_ns.push_back(ns.back());
        prev = d;
      }
    }
    if (sink == 12345.678) std::puts("");
    const Stats st = summarise(ns);
    std::printf("%-10s %10.0f %10.0f %10.0f %12.1f   (%s, touching on %.0f %% of ticks, %.1f queries a tick)\n",
                "contact", st.median, st.p99, st.worst, st.median / empty.median,
                aside > 0 ? "pushed aside into the walls" : "along the way", 100.0 * touching / double(ns.size()),
                double(contact.distanceQueries()) / double(ns.size()));
    if (!touching_ns.empty()) {
      const Stats tt = summarise(touching_ns);
      std::printf("%-10s %10.0f %10.0f %10.0f %12.1f   (the touching ticks alone)\n", "  touching", tt.median, tt.p99,
                  tt.worst, tt.median / empty.median);
    }
  }
  return 0;
}
