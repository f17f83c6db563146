#pragma once
// A scene planned and every guidance method installed on it, for the probe and allocation tests
// and the benchmark.
#include <memory>
#include <string>

#include "ariadne/common/scene.h"
#include "ariadne/guidance/ball_guidance.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/path_guidance.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/roadmap.h"

namespace ariadne::test {

struct GuidedScene {
  Scene scene;
  std::unique_ptr<planner::KauthamPlanner> planner;
  guidance::CellModel model;
  std::vector<Eigen::Vector3d> prm_path;  // method 1's solution path
  std::vector<Eigen::Vector3d> centres;   // channel cell centres, init to goal
  guidance::GuidanceGains gains;
  guidance::PathGuidance path;
  guidance::BallGuidance balls;
  guidance::ChannelGuidance channels;

  explicit GuidedScene(const std::string& file) : scene(loadScene(file)) {
    planner = std::make_unique<planner::KauthamPlanner>(scene);
    if (planner->solve() != planner::PlanStatus::Solved) throw std::runtime_error("no channel in " + file);
    model = planner::makeCellModel(*planner);
    planner::RoadmapPlanner prm(scene, planner::RoadmapKind::Prm, 0, 7);
    auto r = prm.solveSeeded(scene.init, scene.goal, 10.0);
    if (!r.solved) throw std::runtime_error("PRM found no path in " + file);
    prm_path = prm.simplify(r.path);
    for (auto c : planner::channelCells(*planner)) centres.push_back(c.centre);
    centres.front() = scene.init;
    centres.push_back(scene.goal);
    path.install(prm_path, gains);
    balls.install(planner::channelCells(*planner), scene.goal, scene.dim, gains);
    channels.install(&model, gains);
  }
};

// Points every `step` metres along a polyline.
inline std::vector<Eigen::Vector3d> resample(const std::vector<Eigen::Vector3d>& poly, double step) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i + 1 < poly.size(); ++i) {
    const Eigen::Vector3d d = poly[i + 1] - poly[i];
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / step)));
    for (int k = 0; k < n; ++k) out.push_back(poly[i] + d * (double(k) / n));
  }
  out.push_back(poly.back());
  return out;
}

}  // namespace ariadne::test
