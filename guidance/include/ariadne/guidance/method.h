#pragma once
// A guidance method turns the user's configuration and velocity into a force, once per haptic
// tick. Install (setup) allocates and may throw; tick() allocates nothing, takes no lock and
// never throws. Forces are in scene units (N, with positions in scene metres); the ForceFilter
// and the device mapping come after.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstdint>
#include <limits>

namespace ariadne::guidance {

using Vec3 = Eigen::Vector3d;

// Where the tracker believes the user is (docs/guidance.md draws the machine).
enum class GuidanceState : std::uint8_t {
  Idle,         // nothing installed
  Tracking,     // in the current cell (or on the local path through the previous one)
  Straying,     // in a free neighbour that is not the next cell: linear penalty back
  InObstacle,   // in a C_O cell: cubic penalty back
  OutOfBounds,  // behind the start of the local path: pushed forward
  OutOfModel,   // outside the C-space bounds or the cached cells: pushed back in
  AtGoal,       // in the goal cell: snapped to the goal vertex
  AtWindowEnd,  // in the last cell the cached window holds (not the goal's): held at its centre
};
const char* toString(GuidanceState s) noexcept;

// The guiding force by the first paper's terms, F = F_g + F_c + F_r + F_d, and what keeping
// clearance added (`wall`). A method fills the first four, which sum to its force; the renderer
// fills `wall` (the wall penalty less the push into a wall it removed). Scene newtons.
struct ForceParts {
  Vec3 goal = Vec3::Zero();       // F_g: on along the way (a local path's direction, a ball's or the goal's pull)
  Vec3 channel = Vec3::Zero();    // F_c: back onto the path the method holds the hand on
  Vec3 repulsion = Vec3::Zero();  // F_r: out of where it must not be (behind the path, astray, in C_O, off the model)
  Vec3 damping = Vec3::Zero();    // F_d
  Vec3 wall = Vec3::Zero();       // added by keeping clearance
};

struct GuidanceTick {
  Vec3 force = Vec3::Zero();
  ForceParts parts;
  GuidanceState state = GuidanceState::Idle;
  std::int32_t cell = -1;  // current cell, or current segment/ball index for methods 1 and 2
  std::int32_t next = -1;
  // A point the method must bring the user to before it leads on (the next ball's centre: its
  // home ball is entered there), or, `aim_on_line`, the point nearest the user of the line the
  // method holds them on (a local path): the wall is then not kept while the user is farther off
  // it than that point (at a hole's mouth narrower than twice the penalty's reach, both rims
  // would push the hand back from the line it must follow in). NaN: none.
  Vec3 aim = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  bool aim_on_line = false;
  // Real-time safe. Sets the parts and the force to their sum (in the paper's order).
  void setForce(const Vec3& goal, const Vec3& channel, const Vec3& repulsion, const Vec3& damping) noexcept {
    parts.goal = goal;
    parts.channel = channel;
    parts.repulsion = repulsion;
    parts.damping = damping;
    force = goal + channel + repulsion + damping;
  }
};

class ClearanceField;

class GuidanceMethod {
 public:
  virtual ~GuidanceMethod() = default;
  virtual const char* name() const noexcept = 0;
  // Forget the tracking state; the next tick re-acquires from wherever the user is.
  virtual void reset() noexcept = 0;
  virtual GuidanceTick tick(const Vec3& q, const Vec3& v) noexcept = 0;
  // Real-time safe. The clearance the renderer keeps (nullptr: none), before each tick: a method
  // whose targets must lie where the wall penalty lets the hand rest reads it. The field
  // outlives its use, as the renderer's does.
  virtual void useClearance(const ClearanceField* /*field*/) noexcept {}
};

}  // namespace ariadne::guidance
