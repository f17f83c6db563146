// Planner benchmark: every scene planned cold and warm (goal moved, obstacle moved), each harmonic
// function method on the same cells, and OMPL's RRTConnect and PRM on the same FCL checker, all in
// one process so the ratios are fair on a shared machine. Reports median and worst.
//
//   bench_planner [--runs N] [--ompl-seconds S] [--json FILE] SCENE.xml...
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ariadne/common/scene.h"
#include "ariadne/planner/harmonic.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/roadmap.h"

using namespace ariadne;
using namespace ariadne::planner;

namespace {

struct Sample {
  std::vector<double> ms;
  int failures = 0;
  double median() const {
    if (ms.empty()) return NAN;
    auto v = ms;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  }
  double worst() const { return ms.empty() ? NAN : *std::max_element(ms.begin(), ms.end()); }
  nlohmann::json json() const {
    return {{"median_ms", median()}, {"worst_ms", worst()}, {"runs", ms.size() + failures}, {"failures", failures}};
  }
};

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

long peakRssKb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// The obstacle whose box is smallest: moving it is a local change.
std::size_t smallestObstacle(CollisionChecker& c, std::size_t n) {
  std::size_t best = 0;
  double vol = 1e300;
  for (std::size_t i = 0; i < n; ++i) {
    const auto b = c.obstacleBox(i);
    const double v = b.sizes().prod();
    if (v < vol) {
      vol = v;
      best = i;
    }
  }
  return best;
}

// Every harmonic-function method on one decomposition of the scene: time, stalled cells,
// iterations; `factor_nnz` gets the LDLᵀ factor's size with extended floats.
nlohmann::json harmonicMethods(const Scene& scene, std::size_t& factor_nnz) {
  KauthamPlanner p(scene);
  p.solve();
  std::vector<std::uint8_t> passable(p.decomposition().leafCount());
  for (std::size_t i = 0; i < passable.size(); ++i) passable[i] = p.passable(static_cast<std::int32_t>(i));
  nlohmann::json methods = nlohmann::json::object();
  for (auto m :
       {HarmonicMethod::Ldlt, HarmonicMethod::LdltXFloat, HarmonicMethod::LdltLongDouble, HarmonicMethod::LdltDouble,
        HarmonicMethod::GaussSeidel, HarmonicMethod::Sor, HarmonicMethod::LogGaussSeidel}) {
    HarmonicOptions o;
    o.method = m;
    o.max_sweeps = 5000;
    HarmonicFunction hf(o);
    std::vector<double> U;
    const auto t0 = std::chrono::steady_clock::now();
    hf.setup(p.decomposition(), passable);
    hf.solve(p.goalCell(), U);
    const double ms = msSince(t0);
    const auto stalled = HarmonicFunction::stalledCells(p.decomposition(), passable, U, p.goalCell());
    methods[toString(m)] = {{"ms", ms},
                            {"stalled_cells", stalled},
                            {"iterations", hf.stats().iterations},
                            {"converged", hf.stats().converged},
                            {"factor_nonzeros", hf.stats().factor_nonzeros}};
    if (o.method == HarmonicMethod::LdltXFloat) factor_nnz = hf.stats().factor_nonzeros;
  }
  return methods;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Kautham planner against OMPL on the same scenes and checker"};
  std::vector<std::string> scenes;
  int runs = 5;
  double omplSeconds = 10;
  std::string jsonPath;
  app.add_option("scenes", scenes, "scene files")->required();
  app.add_option("--runs", runs, "runs per measurement");
  app.add_option("--ompl-seconds", omplSeconds, "time limit of one OMPL run");
  app.add_option("--json", jsonPath, "write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  RoadmapPlanner::seed(42);

  nlohmann::json all = nlohmann::json::array();
  std::printf("%-14s %7s %8s %9s %9s %9s %9s %9s %9s %8s %8s\n", "scene", "cells", "checks", "cold ms", "worst",
              "goal ms", "obst ms", "RRTC ms", "PRM ms", "cold/best", "warm/cold");
  for (const auto& path : scenes) {
    Scene scene = loadScene(path);
    nlohmann::json row;
    row["scene"] = scene.name;
    row["max_depth"] = scene.planner.max_depth;

    Sample cold, goalMove, obstacleMove, rrt, prm;
    PlanStats stats;
    // The peers run in turn with the Kautham planner, so a noisy spell hits all of them alike.
    RoadmapPlanner rrtPeer(scene, RoadmapKind::RrtConnect), prmPeer(scene, RoadmapKind::Prm);
    for (int r = 0; r < runs; ++r) {
      for (auto* peer : {&rrtPeer, &prmPeer}) {
        auto res = peer->solve(scene.init, scene.goal, omplSeconds);
        Sample& s = peer == &prmPeer ? prm : rrt;
        (res.solved ? s.ms.push_back(res.ms) : void(++s.failures));
      }
      KauthamPlanner p(scene);
      const auto t0 = std::chrono::steady_clock::now();
      const auto st = p.solve();
      const double ms = msSince(t0);
      if (st != PlanStatus::Solved) {
        ++cold.failures;
        continue;
      }
      cold.ms.push_back(ms);
      stats = p.stats();
      // Goal moved to the init configuration (always free), then back: a warm replan each.
      for (const Eigen::Vector3d& g : {scene.init, scene.goal}) {
        const auto t1 = std::chrono::steady_clock::now();
        const auto sg = p.setGoal(g);
        (sg == PlanStatus::Solved ? goalMove.ms.push_back(msSince(t1)) : void(++goalMove.failures));
      }
      if (!scene.obstacles.empty()) {
        const std::size_t k = smallestObstacle(p.checker(), scene.obstacles.size());
        Eigen::Isometry3d pose = scene.obstacles[k].pose;
        pose.translation().x() += 0.01;
        const auto t2 = std::chrono::steady_clock::now();
        const auto so = p.moveObstacle(k, pose);
        (so == PlanStatus::Solved ? obstacleMove.ms.push_back(msSince(t2)) : void(++obstacleMove.failures));
        row["obstacle_move_reused_cells"] = p.stats().cells_reused;
        row["obstacle_move_checks"] = p.stats().collision_checks;
      }
    }
    row["cells"] = stats.cells;
    row["collision_checks"] = stats.collision_checks;
    row["hf_unknowns"] = stats.hf_unknowns;
    row["memory_bytes"] = stats.memory_bytes;
    row["cold"] = cold.json();
    row["cold_decompose_ms"] = stats.decompose_ms;
    row["cold_hf_ms"] = stats.hf_ms;
    row["warm_goal"] = goalMove.json();
    row["warm_obstacle"] = obstacleMove.json();

    // Harmonic function methods on one decomposition.
    std::size_t factorNnz = 0;
    row["hf_methods"] = harmonicMethods(scene, factorNnz);
    row["hf_factor_nonzeros"] = factorNnz;

    row["rrtconnect"] = rrt.json();
    row["prm"] = prm.json();
    const double best = std::min(std::isnan(rrt.median()) ? 1e300 : rrt.median(),
                                 std::isnan(prm.median()) ? 1e300 : prm.median());
    row["cold_over_best_peer"] = cold.median() / best;
    row["warm_goal_over_cold"] = goalMove.median() / cold.median();
    row["warm_obstacle_over_cold"] = obstacleMove.median() / cold.median();
    row["peak_rss_kb"] = peakRssKb();
    std::printf("%-14s %7zu %8lu %9.2f %9.2f %9.3f %9.2f %9.2f %9.2f %8.3f %8.4f\n", scene.name.c_str(), stats.cells,
                static_cast<unsigned long>(stats.collision_checks), cold.median(), cold.worst(), goalMove.median(),
                obstacleMove.median(), rrt.median(), prm.median(), cold.median() / best,
                goalMove.median() / cold.median());
    std::printf("  %-16s", "hf methods:");
    for (auto& [name, m] : row["hf_methods"].items())
      std::printf(" %s %.1f ms (%zu stalled)", name.c_str(), m["ms"].get<double>(),
                  m["stalled_cells"].get<std::size_t>());
    std::printf(
        "\n  peers: RRTConnect %d/%zu solved (worst %.1f ms), PRM %d/%zu solved (worst %.1f ms); peak RSS %ld MiB\n",
        static_cast<int>(rrt.ms.size()), rrt.ms.size() + rrt.failures, rrt.worst(), static_cast<int>(prm.ms.size()),
        prm.ms.size() + prm.failures, prm.worst(), peakRssKb() / 1024);
    std::fflush(stdout);
    all.push_back(row);
  }
  if (!jsonPath.empty()) std::ofstream(jsonPath) << all.dump(2) << "\n";
  return 0;
}
