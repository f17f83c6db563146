#pragma once
// The cells a guidance method reads: geometry, potential, class and adjacency, in flat arrays
// prepared at install time. The planner fills one from its decomposition; the haptic client
// fills one from channel updates. Queries allocate nothing and never throw.
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "ariadne/common/cell.h"

namespace ariadne::guidance {

struct CellModel {
  int dim = 2;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Ones();
  std::vector<Cell> cells;
  std::vector<std::int32_t> adj_offset{0}, adj;  // CSR adjacency
  std::int32_t goal_cell = -1;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();

  std::size_t size() const noexcept { return cells.size(); }
  std::span<const std::int32_t> neighbours(std::int32_t c) const noexcept {
    return {adj.data() + adj_offset[c], adj.data() + adj_offset[c + 1]};
  }
  bool passable(std::int32_t c) const noexcept { return cells[c].cls != CellClass::Obstacle; }
  bool inBounds(const Eigen::Vector3d& q) const noexcept {
    for (int a = 0; a < dim; ++a)
      if (!(q[a] >= lo[a] && q[a] <= hi[a])) return false;
    return true;
  }
  bool adjacent(std::int32_t a, std::int32_t b) const noexcept {
    for (std::int32_t j : neighbours(a))
      if (j == b) return true;
    return false;
  }
  // The cell containing q, searched from `hint` outwards (the user moves continuously: almost
  // always the hint or a neighbour), then over all cells. -1 outside the model.
  std::int32_t locate(const Eigen::Vector3d& q, std::int32_t hint) const noexcept;
  // The cell containing q if it is `near` or one of its neighbours, else -1: a bounded search,
  // for the 1 kHz loop's questions about the cells beside one it knows.
  std::int32_t locateNear(const Eigen::Vector3d& q, std::int32_t near) const noexcept;
  // Eq. 6 (see lowestNeighbour); -1 at the goal or where no neighbour is lower.
  std::int32_t nextCell(std::int32_t c) const noexcept;
};

}  // namespace ariadne::guidance
