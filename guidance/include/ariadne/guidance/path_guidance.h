#pragma once
// Method 1 (section 3 of the second paper): the user is held on a solution path τ of straight
// segments (from a probabilistic roadmap). Segment sa is used inside R_sa (0 <= L_sa <= 1), the
// next one sb inside R_sb (0 <= L_sb <= 1, L_sa > 1), and the shared vertex p inside
// R_p (L_sb < 0, L_sa > 1), so the force stays continuous round the outside of every corner (eq. 8).
#include <vector>

#include "ariadne/guidance/method.h"
#include "ariadne/guidance/safety.h"

namespace ariadne::guidance {

class PathGuidance final : public GuidanceMethod {
 public:
  // Setup: throws std::invalid_argument for fewer than two points or a non-finite point.
  void install(std::vector<Vec3> path, const GuidanceGains& gains);
  const char* name() const noexcept override { return "path"; }
  // The next tick acquires the segment nearest the user (a new window may start behind them).
  void reset() noexcept override {
    segment_ = 0;
    acquired_ = false;
  }
  GuidanceTick tick(const Vec3& q, const Vec3& v) noexcept override;
  std::size_t segment() const noexcept { return segment_; }

 private:
  std::vector<Vec3> path_;
  GuidanceGains g_;
  std::size_t segment_ = 0;
  bool acquired_ = false;
};

}  // namespace ariadne::guidance
