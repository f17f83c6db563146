#pragma once
// A simulated operator: a person's hand holding the stylus of a (simulated) device while following
// a route they chose by looking at the scene. One model, one set of parameters for every guidance
// method; its parameters, their sources and its limits are in docs/experiment.md.
//
//   view      the person's mental map: a grid at their visual resolution whose every cell is
//             looked at from the scene's exact geometry at least as finely as the planner's
//             finest cells (its centre when nothing is near, else the freest of samples over
//             it), so that every passage the planner finds passable is seen. Neighbouring points
//             the robot can move straight between are linked; each free point holds its distance
//             to the goal along the links (a step that keeps less than `margin` from the
//             obstacles counts as longer: a narrow passage is taken through its middle) and its
//             width. It is the person's own route from wherever the hand is, never the planner's
//             cells or channel, and it needs no replanning when guidance takes the hand elsewhere;
//   intention a target point that runs towards the goal down that distance, aiming a look-ahead
//             along the way, at most `lead` ahead of the hand; where the felt force points along
//             another free way, the person lets it lead (a detour of up to `yield_detour` grid
//             steps per step is accepted in the force's direction: route ties and near-ties are
//             resolved by the guidance, walls never); left behind the robot with a wall's
//             corner between (guidance carried the hand round it), it starts again at the
//             robot, from the scene's exact geometry; its speed follows the steering law
//             (speed = width / steering_tau, Accot & Zhai 1997); after seeing a collision the
//             person slows down;
//   hand      an impedance (stiffness, damping, mass) pulling the stylus towards the target, so an
//             external force displaces it by F/K as a compliant hand yields;
//   noise     low-pass motor noise whose size grows with the intended speed (signal-dependent).
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "ariadne/common/collision.h"
#include "ariadne/common/scene.h"
#include "ariadne/haptic/device.h"

namespace ariadne::haptic {

struct OperatorParams {
  // View.
  int grid_2d = 96;            // cells along the longest axis of a 2-D scene (visual resolution)
  int grid_3d = 32;            // the same for 3-D scenes
  double margin = 0.3;         // clearance kept from obstacles where the way allows, in robot radii
  double wall_aversion = 0.0;  // a step next to a wall counts (1 + this·grid/clearance) long
  // Intention (device metres and seconds).
  double steering_tau = 0.17;  // s: intended speed = free width / steering_tau
  double max_speed = 0.08;     // m/s
  double min_speed = 0.004;    // m/s
  double lead = 0.004;         // m the target may run ahead of the hand
  double look_ahead = 0.004;   // m along the route the target aims at
  double caution_s = 1.0;      // s of slowing after a collision is seen
  double caution_ratio = 0.5;  // intended speed while cautious, as a share
  double reaction_s = 0.2;     // s from a collision to the person seeing it
  double onset_s = 0.5;        // s over which the intended speed rises from rest when setting off
  double yield_detour = 2.5;   // grid steps of detour per step accepted along the felt force
  double yield_force = 0.5;    // N of felt force at which that acceptance is full
  // Hand (device units).
  double mass = 0.10;        // kg riding on the stylus
  double stiffness = 250.0;  // N/m
  double damping = 5.0;      // N·s/m
  // Motor noise.
  double noise_base = 0.03;      // N, standard deviation at rest
  double noise_per_speed = 4.0;  // N per m/s of intended speed
  double noise_tau = 0.08;       // s, correlation time
  // A turn of the stylus (SE3 scenes, a device with a rotational axis): turn_at_s after setting
  // off the person turns it by roll, pitch and yaw (degrees in [-180, 180], about the device's
  // axes, applied as the scenes' rpy are), evenly over turn_s, the short way round. All angles
  // 0: no turn.
  double turn_at_s = 1.0;
  double turn_s = 1.0;
  double turn_roll_deg = 0, turn_pitch_deg = 0, turn_yaw_deg = 0;

  // The stylus's turn t seconds after setting off: identity before turn_at_s, the whole turn
  // after turn_at_s + turn_s, slerped between. Real-time safe.
  Eigen::Quaterniond turnAt(double t) const noexcept;
  bool turns() const noexcept { return turn_roll_deg != 0 || turn_pitch_deg != 0 || turn_yaw_deg != 0; }

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
  // A YAML map of the fields above (any subset) over `base`. Throws InputError naming the file,
  // line and field for an unknown field, a value that is not a number, or a bad value.
  static OperatorParams load(const std::string& path, OperatorParams base);
};

class SimulatedOperator {
 public:
  // Setup: plans the route through `scene` (allocates, may take a fraction of a second in 3-D).
  // Throws std::invalid_argument for bad parameters.
  SimulatedOperator(const Scene& scene, const WorkspaceMapping& mapping, const OperatorParams& params = {});

  // Starts a trial: back to the start of the route, noise and rng seeded. Real-time safe.
  void reset(std::uint64_t seed) noexcept;
  // Takes over a hand already at p (device frame), e.g. after the goal moved and the person
  // re-planned: the target starts where the hand is. Real-time safe.
  void resume(const Vec3& p, std::uint64_t seed) noexcept {
    reset(seed);
    if (p.allFinite()) target_ = p;
  }
  const Vec3& goal() const noexcept { return goal_; }
  // The hand's force on the stylus for a tick of dt seconds, given the stylus state and the force
  // the device pushes with (device frame), and whether the robot is in collision now (seen after
  // the reaction time). Real-time safe: no allocation, no lock, no throw; non-finite inputs give
  // a zero force.
  Vec3 handForce(double dt, const Vec3& p, const Vec3& v, const Vec3& felt, bool colliding) noexcept;
  // The same where the person sees the robot at `seen` (device frame), not at the stylus: with
  // contact forces the proxy is held on the free side of a wall the hand pushes into.
  Vec3 handForce(double dt, const Vec3& p, const Vec3& v, const Vec3& felt, bool colliding, const Vec3& seen) noexcept;

  // A heading shown to the person where the device renders no torque (SE2: the target the
  // guidance would turn the robot to), as a device value of the third axis (the arc,
  // haptic/turning.h); NaN: none. The person turns the stylus to it in place of their own
  // route's heading, as they see it: after a lag of reaction_s. Real-time safe.
  void showHeading(double arc) noexcept { shown_ = arc; }

  // Seconds the person's route from init takes at the intended speed (no caution, no force).
  double routeTime() const noexcept;
  // The route the person would take from init (scene), for pictures.
  const std::vector<Vec3>& routeScene() const noexcept { return route_scene_; }
  // False when init cannot reach the goal in the person's view: the person then follows the
  // felt force, or aims straight at the goal when no force is felt.
  bool routeFound() const noexcept { return route_found_; }
  const OperatorParams& params() const noexcept { return p_; }
  const Vec3& target() const noexcept { return target_; }  // device frame

 private:
  std::int32_t node(const Vec3& q) const noexcept;                // grid node holding scene point q, or -1
  bool onMap(const Vec3& device) const noexcept;                  // its node has a way to the goal
  bool fits(const Vec3& device) noexcept;                         // the robot is free there (exact geometry)
  bool clearWay(const Vec3& from, const Vec3& to) noexcept;       // device points, no wall between
  bool inSight(const Vec3& from, const Vec3& to) const noexcept;  // device points, the way between on the map
  Vec3 nodePoint(std::int32_t i) const noexcept;                  // scene
  // Scene point `dist` along the person's route from scene point q, and the width there.
  Vec3 ahead(const Vec3& q, double dist, const Vec3& felt, double* width) const noexcept;

  // The constructor's steps (operator.cpp).
  std::int32_t nodeCount() const noexcept { return n_[0] * n_[1] * n_[2]; }
  Eigen::Vector3i coords(std::int32_t i) const noexcept;
  std::int32_t nodeAt(const Eigen::Vector3i& c) const noexcept;  // -1 outside the grid
  // The nodes within r steps of node i along every axis, into `out`.
  void nodesWithin(std::int32_t i, int r, std::vector<std::int32_t>& out) const;
  double layOutGrid(const Scene& scene);  // n_, cell_size_, offsets_; returns the grid step
  void lookAtCells(const Scene& scene, CollisionChecker& checker, int per_axis, double h);  // rep_, clr_, open_
  static bool segmentFree(CollisionChecker& checker, const Vec3& a, const Vec3& b, double step);
  void findWays(CollisionChecker& checker, double step);  // ways_
  template <class Usable, class Weight>
  void relax(std::vector<double>& dist, std::vector<std::int32_t>* parent, const Usable& usable, const Weight& weight,
             bool any_way) const;
  void spreadClearances();
  void measureWidths();
  std::vector<double> distancesToGoal(const Scene& scene, CollisionChecker& checker, double margin, double h);
  void linkMap(const std::vector<double>& toGoal);
  void leadOntoMap(const std::vector<double>& toGoal);
  void traceRoute(const Scene& scene, const std::vector<double>& toGoal);

  OperatorParams p_;
  WorkspaceMapping map_;
  int dim_ = 2;
  Vec3 lo_ = Vec3::Zero(), cell_size_ = Vec3::Ones(), goal_ = Vec3::Zero();
  double period_ = 0;  // SE2: the heading axis's turn, whose points wrap onto the map (0: none)
  int n_[3] = {1, 1, 1};
  std::vector<std::int32_t> next_;    // per node: the next node towards the goal (-1 at the goal or none)
  std::vector<float> width_;          // per node: free width around it (scene metres)
  std::vector<char> at_goal_;         // per node: the goal is in sight, aim at it directly
  std::vector<float> to_goal_;        // per node: distance to the goal in the person's view (inf: none)
  std::vector<float> to_map_;         // per node: distance to the nearest point on the map (0 on it)
  std::vector<Vec3> rep_;             // per node: the point the person sees of its cell (scene)
  std::vector<float> clr_;            // per node: clearance at rep_ (scene metres; -1: blocked)
  std::vector<char> open_;            // per node: nothing within half the cell's diagonal of its centre
  std::vector<std::uint32_t> ways_;   // per node: bit o set when the robot moves straight to neighbour offsets_[o]
  std::vector<std::uint32_t> links_;  // per node: ways_ between nodes on the map
  std::vector<Eigen::Vector3i> offsets_;
  std::vector<std::int32_t> offset_index_;  // index delta of each offset
  std::vector<Vec3> route_scene_;
  bool route_found_ = false;
  std::unique_ptr<CollisionChecker> walls_;  // the scene as the person sees it, for the target
  // Trial state.
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double since_collision_ = 1e9, caution_left_ = 0, since_start_ = 0;
  bool was_colliding_ = false;
  Vec3 noise_ = Vec3::Zero(), target_ = Vec3::Zero();
  double shown_ = std::numeric_limits<double>::quiet_NaN(), seen_heading_ = shown_;
};

}  // namespace ariadne::haptic
