#pragma once
// When a solve must give up (OMPL's PlannerTerminationCondition, without the thread).
#include <atomic>
#include <chrono>
#include <memory>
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
  // Fires from the n-th time it is asked on (by any thread): a condition that does not depend on
  // the clock, for tests that must cut a solve short at the same place on every machine.
  static Termination afterAsked(long n) {
    Termination t;
    t.asks_ = std::make_shared<std::atomic<long>>(n);
    return t;
  }
  bool operator()() const {
    if (asks_) return asks_->fetch_sub(1, std::memory_order_relaxed) <= 1;
    return deadline_ && std::chrono::steady_clock::now() >= *deadline_;
  }

 private:
  std::optional<std::chrono::steady_clock::time_point> deadline_;
  std::shared_ptr<std::atomic<long>> asks_;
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
