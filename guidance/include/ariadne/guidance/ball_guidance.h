#pragma once
// Method 2 (section 4 of the second paper): attracting balls along the solution channel. For the
// current cell i and the next i+1: B_home^i (centre b_i, radius w_i/2), B_home^(i+1) and
// B_next^i (centre b_(i+1), radius w_i + w_(i+1)/2). Eq. 9 pulls towards b_(i+1); entering
// B_home^(i+1) makes i+1 current. With a clearance field each ball's centre moves off the walls
// to where the wall penalty lets the hand rest (a narrow passage's middle, else the reach), at
// most half its cell: a chain along a passage's edge row of cells would have the hand pass
// beside its balls, held off them by the penalty, and never enter one.
#include <vector>

#include "ariadne/common/cell.h"
#include "ariadne/guidance/method.h"
#include "ariadne/guidance/safety.h"

namespace ariadne::guidance {

class BallGuidance final : public GuidanceMethod {
 public:
  // Setup: throws std::invalid_argument for an empty channel. Forgets the clearance field (the
  // renderer hands it over again before the next tick).
  void install(std::vector<Cell> channel, const Vec3& goal, int dim, const GuidanceGains& gains);
  const char* name() const noexcept override { return "balls"; }
  // The next tick acquires the ball nearest the user (a new window may start behind them).
  void reset() noexcept override {
    current_ = 0;
    acquired_ = false;
  }
  GuidanceTick tick(const Vec3& q, const Vec3& v) noexcept override;
  void useClearance(const ClearanceField* field) noexcept override { field_ = field; }
  std::size_t current() const noexcept { return current_; }
  // Real-time safe. Ball j's centre as the tick uses it (moved off the walls by the field).
  Vec3 home(std::size_t j) const noexcept;

 private:
  // The look-ahead balls' centres (current_ + 1 ..), kept until current_ or the field changes.
  static constexpr std::size_t kLookAhead = 3;
  static constexpr std::size_t kCatchUp = 16;  // how far on a straying hand may take up the thread
  const Vec3& ahead(std::size_t j) noexcept;
  std::vector<Vec3> centre_;
  std::vector<double> width_;
  Vec3 goal_ = Vec3::Zero();
  GuidanceGains g_;
  std::size_t current_ = 0;
  bool acquired_ = false;
  const ClearanceField* field_ = nullptr;
  std::uint64_t ahead_serial_ = 0;  // the field's serial the cache was read from (0: none)
  std::size_t ahead_from_ = std::size_t(-1);
  Vec3 ahead_[kLookAhead];
};

}  // namespace ariadne::guidance
