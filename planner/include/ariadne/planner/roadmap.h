#pragma once
// Sampling-based peers from OMPL (PRM, RRTConnect) on the same FCL checker: the PRM solution path
// of guidance method 1, and the baseline the benchmark compares the Kautham planner against.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "ariadne/common/collision.h"
#include "ariadne/common/scene.h"

namespace ariadne::planner {

enum class RoadmapKind { Prm, RrtConnect };

struct RoadmapResult {
  bool solved = false;
  std::vector<Eigen::Vector3d> path;  // init .. goal, straight segments between waypoints
  double ms = 0;
  std::uint64_t checks = 0;  // state validity checks
};

class RoadmapPlanner {
 public:
  // resolution: motion checks every `resolution` metres along an edge (default: half the finest
  // cell width of the scene's planner settings, so edges cannot jump a wall the cells would see).
  // seed: the planner's samplers and simplifier draw from it alone.
  RoadmapPlanner(const Scene& scene, RoadmapKind kind, double resolution = 0, std::uint32_t seed = 1);
  ~RoadmapPlanner();
  RoadmapPlanner(const RoadmapPlanner&) = delete;
  RoadmapPlanner& operator=(const RoadmapPlanner&) = delete;

  // Plans as OMPL's planner does, within a time limit (the PRM grows its roadmap on a second
  // thread meanwhile, so its path varies from run to run); clears earlier results.
  RoadmapResult solve(const Eigen::Vector3d& init, const Eigen::Vector3d& goal, double seconds);
  // PRM only (std::logic_error otherwise): the roadmap grows in counted steps on this thread
  // until it joins init and goal, so the same scene, query and seed give the same path on any
  // machine at any load; `seconds` bounds the effort (unsolved past it).
  RoadmapResult solveSeeded(const Eigen::Vector3d& init, const Eigen::Vector3d& goal, double seconds);
  // Shortens a path with OMPL's simplifier (same checker) until a pass finds nothing shorter, in
  // a bounded number of steps; the same input and seed give the same output.
  std::vector<Eigen::Vector3d> simplify(const std::vector<Eigen::Vector3d>& path);

  // OMPL's process-wide seed, for the RNGs this planner does not seed itself; call before the
  // first planner exists.
  static void seed(unsigned long s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Method 1's solution path: OMPL's PRM path, simplified, planned for the robot grown by
// `clearance` robot radii (its half-width over the scene's axes) so that the taut path keeps that
// clearance from every corner it turns round. When the grown robot finds none: grown by 0.45 of
// `narrowest` (the smallest free cell of the solution channel, scene metres; +infinity: not
// known) if that is less, then the true robot. Empty when none finds a path (each attempt gets
// half of `seconds`). Reproducible: solveSeeded and simplify with `seed`. `prefer` (scene
// metres, 0: none): a clearance tried first where it is more than `clearance` radii, the wall
// penalty's reach, so that the path does not lead the hand inside the penalty where the
// passages leave room.
std::vector<Eigen::Vector3d> clearSolutionPath(const Scene& scene, const Eigen::Vector3d& init,
                                               const Eigen::Vector3d& goal, double clearance, double seconds,
                                               double narrowest = std::numeric_limits<double>::infinity(),
                                               std::uint32_t seed = 1, double prefer = 0);

}  // namespace ariadne::planner
