#pragma once
// Method 2 (section 4 of the second paper): attracting balls along the solution channel. For the
// current cell i and the next i+1: B_home^i (centre b_i, radius w_i/2), B_home^(i+1) and
// B_next^i (centre b_(i+1), radius w_i + w_(i+1)/2). Eq. 9 pulls towards b_(i+1); entering
// B_home^(i+1) makes i+1 current.
#include <vector>

#include "ariadne/common/cell.h"
#include "ariadne/guidance/method.h"
#include "ariadne/guidance/safety.h"

namespace ariadne::guidance {

class BallGuidance final : public GuidanceMethod {
 public:
  // Setup: throws std::invalid_argument for an empty channel.
  void install(std::vector<Cell> channel, const Vec3& goal, int dim, const GuidanceGains& gains);
  const char* name() const noexcept override { return "balls"; }
  // The next tick acquires the ball nearest the user (a new window may start behind them).
  void reset() noexcept override {
    current_ = 0;
    acquired_ = false;
  }
  GuidanceTick tick(const Vec3& q, const Vec3& v) noexcept override;
  std::size_t current() const noexcept { return current_; }

 private:
  std::vector<Vec3> centre_;
  std::vector<double> width_;
  Vec3 goal_ = Vec3::Zero();
  GuidanceGains g_;
  std::size_t current_ = 0;
  bool acquired_ = false;
};

}  // namespace ariadne::guidance
