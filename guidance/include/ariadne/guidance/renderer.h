#pragma once
// One rendered force per tick: the selected method, then the ForceFilter. Selecting a method (or
// starting guidance) restarts the engage ramp, so no method change reaches the hand as a step.
#include "ariadne/guidance/clearance.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/guidance/method.h"
#include "ariadne/guidance/safety.h"

namespace ariadne::guidance {

class GuidanceRenderer {
 public:
  // Setup: throws std::invalid_argument when a gain, as the hand feels it through `mapping`,
  // exceeds the device, or a limit is not positive. Forces stay in scene newtons; the filter's
  // limits are the device's divided by mapping.force_scale.
  void configure(const DeviceCapabilities& caps, const GuidanceGains& gains, double ramp_s = 0.5,
                 const WorkspaceMapping& mapping = {});
  // Real-time safe. nullptr renders no guidance (the force ramps down at the rate limit).
  void select(GuidanceMethod* method) noexcept;
  // Real-time safe. The same guidance on new data (a new window of cells): no engage ramp, the
  // rate limit smooths the change. From no method it engages as select() does.
  void replace(GuidanceMethod* method) noexcept;
  // Real-time safe: tick, then saturate, rate-limit and finite-check. The method's force is
  // scaled by `gain` (the link watchdog's fade) and ramped on engaging; `contact` (scene
  // newtons, from the virtual environment) adds after the ramp, before the limits.
  Vec3 render(const Vec3& q, const Vec3& v, double dt, const Vec3& contact = Vec3::Zero(), double gain = 1.0) noexcept;
  // Real-time safe. The obstacles' clearance the methods keep (the wall penalty, k_w of the
  // gains); nullptr: none. The field must outlive its use here.
  void setClearance(const ClearanceField* field) noexcept { clearance_ = field; }
  const GuidanceTick& lastTick() const noexcept { return tick_; }
  std::uint8_t lastFlags() const noexcept { return filter_.lastFlags(); }
  GuidanceMethod* method() const noexcept { return method_; }

 private:
  GuidanceMethod* method_ = nullptr;
  const ClearanceField* clearance_ = nullptr;
  double k_w_ = 0, tau_w_ = 0;
  ForceFilter filter_;
  GuidanceTick tick_;
};

}  // namespace ariadne::guidance
