#pragma once
// What ariadne-plan writes: the JSON summary (a contract, docs/planner.md) and the SVG picture.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ariadne/planner/planner.h"

namespace ariadne::planner {

nlohmann::json planJson(const KauthamPlanner& planner);

// A polyline drawn over the cells (a user path, a PRM path, ...).
struct SvgPath {
  std::vector<Eigen::Vector3d> points;
  std::string colour = "#d62728";
  double width_px = 1.5;
  std::string label;
};

// 2-D: cells coloured by potential, C_O cells, obstacles, the channel, init and goal.
// 3-D: the same as two projections, top (x,y) and side (x,z).
std::string planSvg(const KauthamPlanner& planner, const std::vector<SvgPath>& paths = {});

// One picture of several panels side by side (a row of views each in 3-D), e.g. the user paths
// of each guidance method as in Fig. 6 (c–f). Marks are drawn as yellow rings (collisions).
struct SvgPanel {
  std::string title;
  std::vector<SvgPath> paths;
  std::vector<Eigen::Vector3d> marks;
};
std::string planSvg(const KauthamPlanner& planner, const std::vector<SvgPanel>& panels);

}  // namespace ariadne::planner
