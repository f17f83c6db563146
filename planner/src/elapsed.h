#pragma once
// Milliseconds since a steady-clock time point, for the planner's stats. Private to planner/.
#include <chrono>

namespace ariadne::planner {

inline double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace ariadne::planner
