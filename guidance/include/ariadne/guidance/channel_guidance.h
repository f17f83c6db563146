#pragma once
// Method 3: local channels and local paths (the Kautham paper, sections III–V; the second
// paper's section 5), with the finite-state machine that tracks the user from cell to cell
// (docs/guidance.md). F = F_g + F_c + F_r + F_d:
//   F_g = k_g·v_m along the local path (eq. 19),
//   F_c = k_c·v_p towards the local path (eqs 20–23),
//   F_r = k_r·(penalty) back into the current cell when the user strays (eqs 24–27),
//   F_d = −k_d·v.
#include "ariadne/guidance/cell_model.h"
#include "ariadne/guidance/local_path.h"
#include "ariadne/guidance/method.h"
#include "ariadne/guidance/safety.h"

namespace ariadne::guidance {

class ChannelGuidance final : public GuidanceMethod {
 public:
  // Setup. The model must outlive this object and stay unchanged while installed.
  void install(const CellModel* model, const GuidanceGains& gains) noexcept;
  const char* name() const noexcept override { return "channels"; }
  void reset() noexcept override;
  GuidanceTick tick(const Vec3& q, const Vec3& v) noexcept override;

  std::int32_t previousCell() const noexcept { return prev_; }
  std::int32_t currentCell() const noexcept { return cur_; }
  std::int32_t nextCell() const noexcept { return next_; }
  const LocalPath& localPath() const noexcept { return path_; }
  // Cell changes so far (advances to the next cell and re-acquisitions).
  std::uint64_t transitions() const noexcept { return transitions_; }

 private:
  void enter(std::int32_t cell, bool fromPrevious, const Vec3& q) noexcept;  // q: the user

  const CellModel* model_ = nullptr;
  GuidanceGains g_;
  std::int32_t prev_ = -1, cur_ = -1, next_ = -1, hint_ = -1;
  LocalSegment seg_{};
  LocalPath path_{};
  std::uint64_t transitions_ = 0;
};

}  // namespace ariadne::guidance
