#include "ariadne/planner/model.h"

#include <algorithm>
#include <limits>

namespace ariadne::planner {

guidance::CellModel makeCellModel(const KauthamPlanner& P) {
  guidance::CellModel m;
  const auto& s = P.scene();
  const auto& dec = P.decomposition();
  m.dim = s.dim;
  m.lo = s.lo;
  m.hi = s.hi;
  m.cells.reserve(dec.leafCount());
  m.adj_offset.assign(1, 0);
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(dec.leafCount()); ++i) {
    m.cells.push_back(P.cell(i));
    for (std::int32_t j : dec.neighbours(i)) m.adj.push_back(j);
    m.adj_offset.push_back(static_cast<std::int32_t>(m.adj.size()));
  }
  m.goal_cell = P.goalCell();
  m.goal = P.goal();
  return m;
}

std::vector<Cell> channelCells(const KauthamPlanner& P) {
  std::vector<Cell> out;
  for (std::int32_t c : P.channel()) out.push_back(P.cell(c));
  return out;
}

double narrowestChannelCell(const KauthamPlanner& P) {
  double w = std::numeric_limits<double>::infinity();
  for (std::int32_t c : P.channel()) w = std::min(w, P.cell(c).width(P.scene().translations()));
  return w;
}

}  // namespace ariadne::planner
