#pragma once
// The obstacles' clearance, sampled once per world so the 1 kHz loop can ask how near a wall the
// robot is and which way is away from it, in a few hundred nanoseconds and without a collision
// query. Guidance uses it to keep clearance: inside `reach` of an obstacle no method's force may
// point into it, and a wall penalty pushes back out (GuidanceRenderer).
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "ariadne/common/collision.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/guidance/method.h"

namespace ariadne::guidance {

class ClearanceField {
 public:
  // Setup (allocates; seconds at most for large 3-D scenes): samples checker's clearance over
  // the scene's bounds on a grid no coarser than `step` (coarser only to stay within max_nodes),
  // exactly where it is below `reach` plus two grid diagonals, as that bound where it is more, and as 0 inside
  // an obstacle. Throws std::invalid_argument for a step or reach that is not positive and finite.
  // A sample's nearest-obstacle direction is found from its neighbours, or where they show more
  // than one obstacle by central differences of the exact clearance,
  // so the field is exact beside flat walls in any passage that holds a row of samples: a step
  // below its free width. In R3 and SE3 each band sample also keeps the planes of its nearest
  // convex part pairs (below), so that between convex parts the clearance never reads high.
  // The node budget coarsens the step, but not beyond `max_step` unless that needs more than
  // eight budgets.
  void build(CollisionChecker& checker, double reach, double step, std::size_t max_nodes = std::size_t(1) << 20,
             double max_step = std::numeric_limits<double>::infinity());

  bool empty() const noexcept { return values_.empty(); }
  // Unique to each build in this process: a cache keyed on a field tells a new one from an old
  // one that happened to live at the same address.
  std::uint64_t serial() const noexcept { return serial_; }
  double reach() const noexcept { return reach_; }
  double step() const noexcept { return step_; }
  double slack() const noexcept { return 1.0 * step_ * std::sqrt(double(dim_)); }  // the interpolation error bound

  // Clearance at q (nearest(), q clamped into the bounds) and, if asked, its gradient: away
  // from the nearest obstacle, of length about 1 beside one obstacle, less between two (a medial
  // line), 0 where the field is flat (in an obstacle, or far from every one). Real-time safe: no allocation, no lock,
  // no throw; a non-finite q gives +infinity and a zero gradient.
  double at(const Vec3& q, Vec3* gradient = nullptr) const noexcept;

  // The obstacles nearest to q: the clearance and the unit direction away from the nearest one,
  // and the clearance to the nearest on the opposite side (a passage's other wall; +infinity
  // when none is near), each from the samples' own nearest-obstacle directions, so exact beside
  // flat walls however narrow the passage; `slope` is the multilinear blend's (below 1 near a
  // medial line). In R3 and SE3, where the parts' bound reads nearer, it gives all three: with a
  // convex robot among convex obstacles the clearance is then never above the truth.
  // Real-time safe; a non-finite q gives +infinity.
  struct Nearest {
    double clearance = std::numeric_limits<double>::infinity();
    Vec3 away = Vec3::Zero();
    double opposite = std::numeric_limits<double>::infinity();
    double slope = 0;
  };
  Nearest nearest(const Vec3& q) const noexcept;

 private:
  void nearestDirection(CollisionChecker& checker, const Vec3& q, int x, int y, int z, float cap);
  std::size_t index(int x, int y, int z) const noexcept {
    return std::size_t(x) + std::size_t(n_[0]) * (std::size_t(y) + std::size_t(n_[1]) * std::size_t(z));
  }
  std::uint64_t serial_ = 0;
  int dim_ = 2;
  double reach_ = 0, step_ = 0;
  Vec3 lo_ = Vec3::Zero(), hi_ = Vec3::Zero();
  double period_ = 0;  // SE2: the heading axis's turn, whose queries wrap into the bounds (0: none)
  int n_[3] = {0, 0, 0};
  std::vector<float> values_;
  std::vector<float> dirs_;  // per sample, dim_ floats: away from its nearest obstacle (0: none or two)
  // In R3 and SE3, each band sample's nearest pairs of a convex robot part and a convex obstacle
  // part, each with its own plane (its distance and direction): the distance between two convex
  // parts is convex in a translation, so each plane lies below it everywhere, the highest of
  // the corners' planes for a pair bounds that pair's distance from below, and the least over
  // the pairs bounds the clearance. A wall that is not the nearest at any corner (a rim beside
  // the mouth of a passage narrower than two steps) is seen all the same.
  struct PartPlane {
    std::uint32_t pair;
    float distance;
    float away[3];
  };
  static constexpr std::size_t kPartsPerSample = 4;
  std::vector<std::uint32_t> plane_first_;  // per sample, its first plane; one more at the end; empty: none
  std::vector<PartPlane> planes_;
  void partPlanes(CollisionChecker& checker, const Vec3& q, float cap);
  // The part bound at qIn from corners `idx` at `corner` (positions): the least part's bound and
  // its direction, and the least bound of a part facing the other way from it (`opposite`).
  double partBound(const std::size_t* idx, const Vec3* corner, int corners, const Vec3& qIn, Vec3& away,
                   double& opposite) const noexcept;
};

// The field guidance keeps: reach = `reach_radii` robot radii (0.5 by default: a robot radius
// would close the mouths of passages narrower than two), but at least `min_reach` scene metres
// (the client and the experiment ask for kMinWallReachFelt at the device, the overload below: a cushion thinner than
// the hand's tremor is not felt before the wall), sampled at half the smallest of the reach, the
// robot radius and the planner's finest cell. Setup: allocates, throws std::invalid_argument for
// reach ≤ 0.
ClearanceField guidanceClearance(CollisionChecker& checker, double reach_radii = 0.5, double min_reach = 0);
constexpr double kMinWallReachFelt = 0.001;  // device metres
// That field's reach, scene metres: `reach_radii` robot radii, at least kMinWallReachFelt at the
// device through `mapping`.
double guidanceReach(double robot_radius, double reach_radii, const WorkspaceMapping& mapping) noexcept;
// The same with min_reach = kMinWallReachFelt at the device through `mapping`.
ClearanceField guidanceClearance(CollisionChecker& checker, double reach_radii, const WorkspaceMapping& mapping);

// Where the wall penalty lets the hand rest near p: p moved away from its nearest obstacle to
// min(reach, (c + c_opposite)/2) of clearance (a narrow passage's middle, else the reach), by at
// most `cap`; p itself where it is beyond the reach or the field is empty. A method's targets
// (a ball's centre) lie there, or the penalty and the method pull against each other.
// Real-time safe.
Vec3 restPoint(const ClearanceField& field, const Vec3& p, double cap) noexcept;

// The guiding force kept off the walls: within the field's reach of an obstacle, the part of f
// that pushes towards it is removed (unless two obstacles are equally near, as in a passage
// narrower than the reach, where the way on leads between them, or the hand is already nearer
// the wall than `aim`, a point the method must bring it to) and the wall penalty
// k_w·(reach − c) pushes away from it. With the hand's velocity v and tau > 0, c is read tau
// ahead at the speed it approaches the wall (c − tau·v_in): a fast approach meets the removal
// and the penalty before the reach, and within it the penalty gains a one-sided damper k_w·tau.
// With `aim_on_line` the aim is the nearest point of the line the method holds the hand on:
// nothing is removed or added while the hand is more than a tenth of the reach off the line and
// farther off the walls than that point (it must come nearer them to reach the line); within a
// tenth of the reach of the line, or on it, the wall is kept as without an aim.
// Real-time safe.
Vec3 keepClearance(const ClearanceField& field, const Vec3& q, const Vec3& f, double k_w,
                   const Vec3& aim = Vec3::Constant(std::numeric_limits<double>::quiet_NaN()),
                   const Vec3& v = Vec3::Zero(), double tau = 0.0, bool aim_on_line = false) noexcept;

}  // namespace ariadne::guidance
