#pragma once
// The planner's C-space model as the guidance methods read it.
#include "ariadne/guidance/cell_model.h"
#include "ariadne/planner/planner.h"

namespace ariadne::planner {

// Every leaf with its potential and class, the adjacency, and the goal. Setup time: allocates.
guidance::CellModel makeCellModel(const KauthamPlanner& planner);

// The solution channel as cells (centre, size, potential), init to goal, for the attracting balls.
std::vector<Cell> channelCells(const KauthamPlanner& planner);
// The smallest width of the solution channel's cells, scene metres (+infinity without a channel).
double narrowestChannelCell(const KauthamPlanner& planner);

}  // namespace ariadne::planner
