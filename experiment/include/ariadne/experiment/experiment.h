#pragma once
// The Table 1 experiment without a person: the simulated operator drives the simulated device
// under each guidance method, in simulated time, with the robot checked against the obstacles at
// every tick. docs/experiment.md defines every measure; docs/results.md holds the tables.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ariadne/common/collision.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/ball_guidance.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/path_guidance.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/contact.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/guidance/clearance.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/sim_device.h"
#include "ariadne/planner/planner.h"

namespace ariadne::experiment {

using Vec3 = Eigen::Vector3d;

enum class Method : std::uint8_t { None, Path, Balls, Channels };
const char* toString(Method m) noexcept;
const char* paperName(Method m) noexcept;  // the row label of Table 1
// "none|path|balls|channels|all"; throws std::invalid_argument naming the accepted words.
std::vector<Method> parseMethods(const std::string& word);

struct ExperimentConfig {
  double time_limit_s = 60;          // a trial that has not reached the goal by then fails (0: auto, Experiment)
  double goal_tolerance = 0;         // scene metres; 0 = 1 % of the longest bounds extent
  double log_rate_hz = 30.3;         // trajectory samples per second (Table 1's samples/time ratio)
  double episode_gap_s = 0.05;       // a contact episode ends after this long free
  std::int64_t period_ns = 1000000;  // 1 kHz
  double engage_ramp_s = 0.5;
  guidance::GuidanceGains felt_gains;  // as the hand feels them (device units); mapped to the scene
  haptic::OperatorParams op;
  haptic::SimDeviceParams device;
  std::uint64_t seed = 1;
  double prm_time_s = 10;       // budget for method 1's roadmap
  double path_clearance = 0.5;  // method 1's path keeps this many robot radii from obstacles
  // Contact forces from the virtual environment: a proxy keeps the robot the user sees on the
  // free side of every surface, and the hand feels the wall. Off: the papers' condition, where
  // obstacles are only counted.
  bool contact = true;
  haptic::ContactParams contact_params;
  // Guidance keeps clearance: the wall penalty's reach, in robot radii (0: none).
  double wall_reach = 0.5;
  // SE2: the device's turning axis renders the guidance's rotational part as a torque; false: it
  // renders none, and the person is shown the heading the guidance would turn to.
  bool torque = true;
};

struct TrialResult {
  Method method = Method::None;
  int trial = 0;
  bool completed = false;
  int collisions = 0;        // contact episodes
  double time_s = 0;         // to the goal, or the time limit
  int samples = 0;           // logged trajectory samples until the end of the trial
  double path_length_m = 0;  // scene metres travelled by the robot
  // Deepest penetration, scene metres: with contact on, how far the device went beyond the
  // proxy; off, the robot's exit depth from the obstacles.
  double max_penetration_m = 0;
  double peak_force_n = 0;  // largest force sent to the device, newtons
  std::uint64_t ticks = 0;
  haptic::LoopStats loop;                       // deadlines, overruns and lateness (all zero in simulated time)
  std::vector<Vec3> trajectory;                 // the logged samples (scene; SE2: x, y, θ in radians)
  std::vector<Vec3> forces;                     // device force at each logged sample (N)
  std::vector<guidance::GuidanceState> states;  // tracker state at each logged sample
  std::vector<Vec3> devices;                    // the device's own scene position at each logged sample
  std::vector<guidance::ForceParts> parts;      // the method's force by the paper's terms (device N)
  std::vector<Vec3> collision_marks;            // where each contact episode began
};

struct Stat {
  double mean = 0, sd = 0;
};
struct MethodSummary {
  Method method = Method::None;
  int trials = 0;
  double success_rate = 0;
  Stat collisions, time_s, samples, path_length_m;  // time, samples and length over completed trials
  double max_penetration_m = 0, peak_force_n = 0;
};
MethodSummary summarize(Method m, const std::vector<TrialResult>& trials);

// Evenly spread unit directions: 16 in 2-D, 98 in 3-D (a 5x5x5 cube's surface lattice).
std::vector<Vec3> exitDirections(int dim);
// How far the robot at a colliding q must move to be free: the shortest exit over `dirs`, each
// found by marching in `step`s then bisecting to `tolerance`. An upper bound on the penetration
// depth, tight to the direction spacing; 0 when q is free. Allocates nothing.
double exitDepth(CollisionChecker& checker, const Vec3& q, const std::vector<Vec3>& dirs, double step,
                 double tolerance);

class Experiment {
 public:
  // Setup: plans the scene, builds the PRM path and every method, plans the operator's route.
  // Throws std::runtime_error when a requested guided method has nothing to guide along (no
  // channel, no PRM path) and std::invalid_argument for bad configuration.
  Experiment(const Scene& scene, const ExperimentConfig& config, const std::vector<Method>& methods);
  ~Experiment();

  // One trial. Same trial index → same operator noise for every method (common random numbers),
  // so methods are compared on equal hands. Simulated time runs as fast as the CPU allows; real
  // time runs the same body at absolute 1 kHz deadlines (the loop benchmark). The body allocates
  // nothing: its logs are reserved before the loop starts.
  enum class Time { Simulated, Real };
  TrialResult run(Method m, int trial, Time time = Time::Simulated);

  // Setup: a new limit for the trials that follow (> 0 s).
  void setTimeLimit(double seconds);

  const Scene& scene() const noexcept { return scene_; }
  // The scene as the guidance measures it: scene() but in SE2, where the heading is an arc
  // (common/scene.h's headingInArc at the robot's swing, unrolled from headingCut()).
  const Scene& guidedScene() const noexcept { return guided_; }
  double headingCut() const noexcept { return cut_; }
  const planner::KauthamPlanner& planner() const noexcept { return *planner_; }
  const haptic::SimulatedOperator& op() const noexcept { return *operator_; }
  const std::vector<Vec3>& prmPath() const noexcept { return prm_path_; }
  const guidance::WorkspaceMapping& mapping() const noexcept { return mapping_; }
  const guidance::GuidanceGains& sceneGains() const noexcept { return gains_; }
  double goalTolerance() const noexcept { return goal_tol_; }
  const ExperimentConfig& config() const noexcept { return cfg_; }

 private:
  guidance::GuidanceMethod* method(Method m) noexcept;
  void measureHeadingInArc(bool solved, std::vector<Cell>& channel);

  Scene scene_, guided_;
  ExperimentConfig cfg_;
  guidance::WorkspaceMapping mapping_;
  guidance::GuidanceGains gains_;
  std::unique_ptr<planner::KauthamPlanner> planner_;
  guidance::CellModel model_;
  std::vector<Vec3> prm_path_, guided_path_;  // the PRM path in the scene's and in the guidance's measure
  bool turning_ = false;                      // SE2: the device's yaw is the robot's heading
  double radius_ = 0, cut_ = 0, lever_ = 0;   // SE2: the arc's radius (scene m), cut (rad), lever (device m)
  guidance::PathGuidance path_;
  guidance::BallGuidance balls_;
  guidance::ChannelGuidance channels_;
  std::unique_ptr<haptic::SimulatedOperator> operator_;
  std::unique_ptr<CollisionChecker> checker_;
  guidance::ClearanceField clearance_;
  std::vector<Vec3> exit_dirs_;
  double goal_tol_ = 0.01;
  bool have_path_ = false, have_channel_ = false;
};

// {"results": [{"method", "trials", "success_rate", "collisions_mean", "time_mean_s",
// "samples_mean", "path_length_mean_m", "max_penetration_m", "peak_force_n", ... sd keys,
// "per_trial": [{"trial", "completed", "collisions", "time_s", "samples", "path_length_m",
// "max_penetration_m", "peak_force_n", "end" (the last logged position), "collision_marks":
// [[x, y(, z)], ...]}]}], ...}; per_trial
// holds `trials[i]` for rows[i] (empty when not given).
nlohmann::json resultsJson(const Experiment& e, const std::vector<MethodSummary>& rows,
                           const std::vector<std::vector<TrialResult>>& trials = {});
// The table shaped like Table 1 (mean ± sd), as text.
std::string resultsTable(const std::vector<MethodSummary>& rows);
// Every trial's logged samples as CSV, one row each (at the log rate, 30.3 Hz): method, trial, t_s,
// the robot the user sees (x, y, z: the proxy with contact on), the device force (fx, fy, fz, N)
// and the guidance state. `trials[i]` are the trials of one method.
std::string traceCsv(const std::vector<std::vector<TrialResult>>& trials, double log_rate_hz);
// Fig. 6 (c–f): one panel per method with every trial's user path and its collision marks.
std::string resultsSvg(const Experiment& e, const std::vector<Method>& methods,
                       const std::vector<std::vector<TrialResult>>& trials);

}  // namespace ariadne::experiment
