// Planner benchmark: every scene planned cold and warm (goal moved, obstacle moved), each harmonic
// function method on the same cells, and OMPL's RRTConnect and PRM on the same FCL checker, all in
// one process so the ratios are fair on a shared machine. Reports median and worst. With
// --refine both and several --max-depth, a growth table: each refinement at each depth, and what
// each level cost against the one before.
//
//   bench_planner [--runs N] [--ompl-seconds S] [--refine scene|full|channel|both]
//                 [--max-depth D]... [--no-peers] [--no-hf-methods] [--json FILE] SCENE.xml...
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

// SE3: the slice re-planned warm for init's orientation turned 0.05 rad about z, and back.
void sliceReplans(KauthamPlanner& p, const Scene& scene, Sample& slice) {
  if (scene.topology() != Space::SE3 || p.status() != PlanStatus::Solved) return;
  for (const Eigen::Vector3d& rpy : {Eigen::Vector3d(scene.init_rpy + Eigen::Vector3d(0, 0, 0.05)), scene.init_rpy}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto st = p.setOrientation(rpy);
    (st == PlanStatus::Solved ? slice.ms.push_back(msSince(t0)) : void(++slice.failures));
  }
}

struct Options {
  int runs = 5;
  double ompl_seconds = 10;
  bool peers = true, hf_methods = true;
};

// One row: the scene as given, cold and warm, beside the peers (which run in turn with it, so a
// noisy spell hits all of them alike).
nlohmann::json measure(const Scene& scene, const std::string& label, const Options& o) {
  nlohmann::json row;
  row["scene"] = scene.name;
  row["label"] = label;
  row["max_depth"] = scene.planner.max_depth;
  row["refine"] = refinesAlongChannel(scene) ? "channel" : "full";
  Sample cold, goalMove, obstacleMove, request, slice, rrt, prm;
  PlanStats stats;
  RoadmapPlanner rrtPeer(scene, RoadmapKind::RrtConnect), prmPeer(scene, RoadmapKind::Prm);
  for (int r = 0; r < o.runs; ++r) {
    for (auto* peer : {&rrtPeer, &prmPeer}) {
      if (!o.peers) break;
      auto res = peer->solve(scene.init, scene.goal, o.ompl_seconds);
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
    double length = 0;
    for (std::size_t i = 1; i < p.channel().size(); ++i)
      length += p.decomposition().distance(p.decomposition().centre(p.channel()[i]),
                                           p.decomposition().centre(p.channel()[i - 1]));  // SE2: the turn's arc
    row["channel_length"] = length;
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
    sliceReplans(p, scene, slice);
    // Refined along the channel: a user standing in undecided cells with a free centre (up to
    // five, spread over the leaves) asks for a refinement there, one after the other.
    if (refinesAlongChannel(scene) && p.status() == PlanStatus::Solved) {
      std::vector<Eigen::Vector3d> places;
      for (std::size_t l = 0; l < p.decomposition().leafCount(); ++l)
        if (p.undecided(std::int32_t(l)) && !p.checker().inCollision(p.cell(std::int32_t(l)).centre))
          places.push_back(p.cell(std::int32_t(l)).centre);
      for (std::size_t k = 0; k < 5 && !places.empty(); ++k) {
        const Eigen::Vector3d q = places[k * places.size() / 5];
        if (!p.undecided(p.decomposition().locate(q))) continue;
        bool changed = false;
        const auto t3 = std::chrono::steady_clock::now();
        const auto sr = p.refineAt(q, changed);
        (sr == PlanStatus::Solved ? request.ms.push_back(msSince(t3)) : void(++request.failures));
      }
    }
  }
  row["cells"] = stats.cells;
  row["collision_checks"] = stats.collision_checks;
  row["hf_unknowns"] = stats.hf_unknowns;
  row["memory_bytes"] = stats.memory_bytes;
  row["refine_rounds"] = stats.refine_rounds;
  row["cold"] = cold.json();
  row["cold_decompose_ms"] = stats.decompose_ms;
  row["cold_hf_ms"] = stats.hf_ms;
  row["warm_goal"] = goalMove.json();
  row["warm_obstacle"] = obstacleMove.json();
  row["refine_on_request"] = request.json();
  row["refine_on_request_over_cold"] = request.median() / cold.median();
  row["slice_replan"] = slice.json();  // SE3: a new orientation, warm
  row["slice_replan_over_cold"] = slice.median() / cold.median();
  if (o.hf_methods) {  // the harmonic function's methods on one decomposition
    std::size_t factorNnz = 0;
    row["hf_methods"] = harmonicMethods(scene, factorNnz);
    row["hf_factor_nonzeros"] = factorNnz;
  }
  row["rrtconnect"] = rrt.json();
  row["prm"] = prm.json();
  const double best = std::min(std::isnan(rrt.median()) ? 1e300 : rrt.median(),
                               std::isnan(prm.median()) ? 1e300 : prm.median());
  const double overBest = o.peers ? cold.median() / best : NAN;
  row["cold_over_best_peer"] = overBest;
  row["warm_goal_over_cold"] = goalMove.median() / cold.median();
  row["warm_obstacle_over_cold"] = obstacleMove.median() / cold.median();
  row["peak_rss_kb"] = peakRssKb();
  std::printf("%-22s %7zu %8lu %9.2f %9.2f %9.3f %9.2f %9.2f %9.2f %8.3f %8.4f %6.1f %8.3f\n", label.c_str(),
              stats.cells, static_cast<unsigned long>(stats.collision_checks), cold.median(), cold.worst(),
              goalMove.median(), obstacleMove.median(), rrt.median(), prm.median(), overBest,
              goalMove.median() / cold.median(), static_cast<double>(stats.memory_bytes) / (1 << 20),
              request.median() / cold.median());
  if (!request.ms.empty())
    std::printf("  refinement on request: %zu places, median %.2f ms, worst %.2f ms\n", request.ms.size(),
                request.median(), request.worst());
  if (!slice.ms.empty())
    std::printf(
        "  slice re-planned for a new orientation (0.05 rad about z, and back): median %.2f ms, worst %.2f "
        "ms, %.3f of a cold plan\n",
        slice.median(), slice.worst(), slice.median() / cold.median());
  if (o.hf_methods) {
    std::printf("  %-16s", "hf methods:");
    for (auto& [name, m] : row["hf_methods"].items())
      std::printf(" %s %.1f ms (%zu stalled)", name.c_str(), m["ms"].get<double>(),
                  m["stalled_cells"].get<std::size_t>());
    std::printf("\n");
  }
  if (o.peers)
    std::printf(
        "  peers: RRTConnect %d/%zu solved (worst %.1f ms), PRM %d/%zu solved (worst %.1f ms); peak RSS %ld MiB\n",
        static_cast<int>(rrt.ms.size()), rrt.ms.size() + rrt.failures, rrt.worst(), static_cast<int>(prm.ms.size()),
        prm.ms.size() + prm.failures, prm.worst(), peakRssKb() / 1024);
  std::fflush(stdout);
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Kautham planner against OMPL on the same scenes and checker"};
  std::vector<std::string> scenes;
  std::vector<int> depths;
  std::string refine = "scene", jsonPath;
  Options o;
  bool noPeers = false, noHf = false;
  app.add_option("scenes", scenes, "scene files")->required();
  app.add_option("--runs", o.runs, "runs per measurement")->check(CLI::Range(1, 1000));
  app.add_option("--ompl-seconds", o.ompl_seconds, "time limit of one OMPL run");
  app.add_option("--refine", refine, "the scene's refinement, full, channel, or both (a row each)")
      ->check(CLI::IsMember({"scene", "full", "channel", "both"}));
  app.add_option("--max-depth", depths, "plan at these depths instead of the scene's (a row each)")
      ->check(CLI::Range(1, 30));
  app.add_flag("--no-peers", noPeers, "leave OMPL out (no ratio against it)");
  app.add_flag("--no-hf-methods", noHf, "leave out the harmonic function's methods");
  app.add_option("--json", jsonPath, "write the figures as JSON");
  CLI11_PARSE(app, argc, argv);
  o.peers = !noPeers;
  o.hf_methods = !noHf;
  RoadmapPlanner::seed(42);

  nlohmann::json all = nlohmann::json::array();
  std::printf("%-22s %7s %8s %9s %9s %9s %9s %9s %9s %8s %8s %6s %8s\n", "scene", "cells", "checks", "cold ms", "worst",
              "goal ms", "obst ms", "RRTC ms", "PRM ms", "cold/best", "warm/cold", "MiB", "req/cold");
  for (const auto& path : scenes) {
    const Scene base = loadScene(path);
    std::vector<Refinement> kinds{base.planner.refine};
    if (refine == "full") kinds = {Refinement::Full};
    if (refine == "channel") kinds = {Refinement::Channel};
    if (refine == "both") kinds = {Refinement::Full, Refinement::Channel};
    const std::vector<int> ds = depths.empty() ? std::vector<int>{base.planner.max_depth} : depths;
    for (const Refinement kind : kinds) {
      double before = NAN;
      for (const int d : ds) {
        Scene scene = base;
        scene.planner.refine = kind;
        scene.planner.max_depth = d;
        std::string label = scene.name;
        if (refine != "scene") label += kind == Refinement::Channel ? "/channel" : "/full";
        if (!depths.empty()) label += "/d" + std::to_string(d);
        nlohmann::json row = measure(scene, label, o);
        const double cold = row["cold"]["median_ms"].get<double>();
        row["cold_over_one_level_less"] = std::isnan(before) ? NAN : cold / before;
        if (!std::isnan(before)) std::printf("  this level cost %.2fx the one before\n", cold / before);
        before = cold;
        all.push_back(row);
      }
    }
  }
  if (!jsonPath.empty()) std::ofstream(jsonPath) << all.dump(2) << "\n";
  return 0;
}
