#include "ariadne/guidance/cell_model.h"

namespace ariadne::guidance {

std::int32_t CellModel::locate(const Eigen::Vector3d& q, std::int32_t hint) const noexcept {
  if (!inBounds(q) || cells.empty()) return -1;
  const auto n = static_cast<std::int32_t>(cells.size());
  if (hint >= 0 && hint < n) {
    if (cells[hint].contains(q, dim)) return hint;
    for (std::int32_t j : neighbours(hint))
      if (cells[j].contains(q, dim)) return j;
    for (std::int32_t j : neighbours(hint))
      for (std::int32_t k : neighbours(j))
        if (cells[k].contains(q, dim)) return k;
  }
  for (std::int32_t i = 0; i < n; ++i)
    if (cells[i].contains(q, dim)) return i;
  return -1;  // a window of cells need not cover the bounds
}

std::int32_t CellModel::locateNear(const Eigen::Vector3d& q, std::int32_t near) const noexcept {
  if (near < 0 || near >= static_cast<std::int32_t>(cells.size()) || !inBounds(q)) return -1;
  if (cells[near].contains(q, dim)) return near;
  for (std::int32_t j : neighbours(near))
    if (cells[j].contains(q, dim)) return j;
  return -1;
}

std::int32_t CellModel::nextCell(std::int32_t c) const noexcept {
  if (c < 0 || c == goal_cell) return -1;
  return lowestNeighbour(
      c, neighbours(c), [&](std::int32_t i) { return cells[i].potential; },
      [&](std::int32_t i) { return cells[i].cls; }, [&](std::int32_t i) { return passable(i); });
}

}  // namespace ariadne::guidance
