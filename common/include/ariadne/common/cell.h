#pragma once
// Cells of the C-space model as both server and client see them.
#include <Eigen/Core>
#include <cstdint>
#include <span>

namespace ariadne {

// The three sets of eq. 2 of the Kautham paper: C = C_H1 ∪ C_F ∪ C_O.
enum class CellClass : std::uint8_t {
  Channel = 0,   // C_H1: on the planner's solution channel, transparency >= Δ_acceptance
  Free = 1,      // C_F: transparency >= Δ_obstacle, not in C_H1
  Obstacle = 2,  // C_O: transparency < Δ_obstacle
};

const char* toString(CellClass c) noexcept;

// An axis-aligned cell of the 2^d-tree. In 2-D, centre.z() is the scene height and size.z() is 0.
struct Cell {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // edge length per axis
  double potential = 0.0;                          // U: 0 at the goal, rising away from it; +inf where unreachable
  double transparency = 0.0;                       // share of checked samples that are free, in [0, 1]
  CellClass cls = CellClass::Free;
  int level = 0;

  // Smallest edge among the C-space axes: the paper's scalar cell size w.
  double width(int dim) const noexcept {
    double w = size.x();
    for (int a = 1; a < dim; ++a) w = size[a] < w ? size[a] : w;
    return w;
  }
  // Closed-box containment over the first dim axes.
  bool contains(const Eigen::Vector3d& q, int dim) const noexcept {
    for (int a = 0; a < dim; ++a)
      if (q[a] < centre[a] - 0.5 * size[a] || q[a] > centre[a] + 0.5 * size[a]) return false;
    return true;
  }
};

// Eq. 6 of the Kautham paper over any cell graph: the neighbour with the lowest potential, only
// among C_H1 neighbours when the cell is in C_H1 (all of them if none of those is lower); ties go
// to the lower id. -1 when no neighbour is lower. No allocation; safe on the 1 kHz path.
template <class Potential, class ClassOf, class Passable>
std::int32_t lowestNeighbour(std::int32_t cell, std::span<const std::int32_t> neighbours, Potential&& potential,
                             ClassOf&& classOf, Passable&& passable) noexcept {
  const bool inChannel = classOf(cell) == CellClass::Channel;
  for (int pass = 0; pass < 2; ++pass) {
    std::int32_t best = -1;
    double bestU = potential(cell);
    for (std::int32_t j : neighbours) {
      if (!passable(j)) continue;
      if (pass == 0 && inChannel && classOf(j) != CellClass::Channel) continue;
      const double u = potential(j);
      if (u < bestU || (u == bestU && best >= 0 && j < best)) {
        best = j;
        bestU = u;
      }
    }
    if (best >= 0 || !inChannel) return best;
  }
  return -1;
}

}  // namespace ariadne
