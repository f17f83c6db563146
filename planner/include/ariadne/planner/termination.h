#pragma once
// When a solve must give up (OMPL's PlannerTerminationCondition, without the thread).
#include <chrono>
#include <optional>

namespace ariadne::planner {

class Termination {
 public:
  static Termination never() { return Termination(); }
  static Termination after(std::chrono::steady_clock::duration budget) {
    Termination t;
    t.deadline_ = std::chrono::steady_clock::now() + budget;
    return t;
  }
  bool operator()() const { return deadline_ && std::chrono::steady_clock::now() >= *deadline_; }

 private:
  std::optional<std::chrono::steady_clock::time_point> deadline_;
};

// What a solve ended with. Setup errors throw instead.
enum class PlanStatus {
  Solved,        // a channel from init to goal exists
  NoChannel,     // init and goal are not connected through free cells at max-depth
  InvalidQuery,  // init or goal outside the bounds or in collision
  TooManyCells,  // the tree would exceed max-cells
  Timeout,       // the termination condition fired
};
const char* toString(PlanStatus s) noexcept;

}  // namespace ariadne::planner
