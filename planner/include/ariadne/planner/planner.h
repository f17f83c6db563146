#pragma once
// The Kautham planner (section II of the first paper): deterministic sampling, 2^d-tree cells with
// transparency, lazy collision checks, the harmonic function and the solution channel, with warm
// replanning when the goal or an obstacle moves. OMPL-style: construct with a problem (the scene),
// then solve(termination) -> status. Setup errors throw; solve() reports through its status.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "ariadne/common/cell.h"
#include "ariadne/common/collision.h"
#include "ariadne/common/scene.h"
#include "ariadne/planner/decomposition.h"
#include "ariadne/planner/harmonic.h"
#include "ariadne/planner/termination.h"

namespace ariadne::planner {

struct PlanStats {
  std::size_t cells = 0, cells_free = 0, cells_mixed = 0, cells_obstacle = 0;  // leaves by transparency 1, (0,1), 0
  std::uint64_t samples = 0;                                                   // SDK samples checked
  std::uint64_t collision_checks = 0;  // FCL queries: samples plus centre clearances
  std::uint64_t cells_reused = 0;      // warm rebuilds: cells copied without a query
  int hf_iterations = 0;
  std::size_t hf_unknowns = 0;
  std::size_t stalled_cells = 0;  // must be 0 (see HarmonicFunction::stalledCells)
  double decompose_ms = 0, hf_ms = 0, channel_ms = 0, plan_ms = 0;
  std::size_t memory_bytes = 0;
  int refine_rounds = 0;         // Refinement::Channel: rounds that split the channel's capped cells
  std::size_t cells_capped = 0;  // leaves left undecided at their cap (impassable in the model)
};

class KauthamPlanner {
 public:
  // Builds the collision model, one per decomposition thread (threads = 0: one per core, at most
  // 8). Throws InputError for a scene FCL cannot model.
  explicit KauthamPlanner(const Scene& scene, unsigned threads = 0);

  // Cold plan: decomposition, harmonic function, channel.
  PlanStatus solve(const Termination& stop = Termination::never());
  // Warm replans. The cells stay (goal) or are rebuilt only near the change (obstacle); the
  // factorisation is reused when the set of free cells is unchanged.
  PlanStatus setGoal(const Eigen::Vector3d& goal, const Termination& stop = Termination::never());
  PlanStatus setInit(const Eigen::Vector3d& init);
  PlanStatus moveObstacle(std::size_t index, const Eigen::Isometry3d& pose,
                          const Termination& stop = Termination::never());
  // SE3: plans the slice of another orientation (roll pitch yaw), warm: only the cells that can
  // meet an obstacle at the old orientation or the new one are classified again, so with the
  // full build the tree is the one a cold plan at that orientation builds. Setup: throws
  // std::invalid_argument in another space or for a non-finite orientation.
  PlanStatus setOrientation(const Eigen::Vector3d& rpy, const Termination& stop = Termination::never());
  // SE3: the slice's orientation (init_rpy until setOrientation); zero in other spaces.
  const Eigen::Vector3d& orientation() const noexcept { return orientation_; }
  // Refined along the channel: refines the undecided cells on the way from q to the nearest cell
  // that leads on, for a user who left the refined corridor, and if any split (`changed`) solves
  // the harmonic function on the new cells with the others held. The query stays; a q outside the
  // bounds or in collision changes nothing, and so does any q once requests have taken the tree
  // to four times the cells the last plan settled on. Cut short by `stop`, what was refined stays
  // and is solved.
  PlanStatus refineAt(const Eigen::Vector3d& q, bool& changed, const Termination& stop = Termination::never());
  // The leaf is undecided: left at its cap (impassable in the model; refineAt can split it).
  bool undecided(std::int32_t leaf) const noexcept { return dec_.leafNode(leaf).capped; }

  const Scene& scene() const noexcept { return checker_.scene(); }
  // The query as it stands after setInit/setGoal (the scene keeps the one it was loaded with).
  const Eigen::Vector3d& init() const noexcept { return init_; }
  const Eigen::Vector3d& goal() const noexcept { return goal_; }
  CollisionChecker& checker() noexcept { return checker_; }
  const Decomposition& decomposition() const noexcept { return dec_; }
  const std::vector<double>& potentials() const noexcept { return potential_; }
  bool passable(std::int32_t leaf) const noexcept { return passable_[leaf] != 0; }
  CellClass cellClass(std::int32_t leaf) const noexcept { return cls_[leaf]; }
  // Leaf with potential and class filled in.
  Cell cell(std::int32_t leaf) const;

  // The solution channel C_H1 in order, init cell first, goal cell last (empty without one).
  const std::vector<std::int32_t>& channel() const noexcept { return channel_; }
  std::int32_t initCell() const noexcept { return init_cell_; }
  std::int32_t goalCell() const noexcept { return goal_cell_; }
  // Eq. 6: the neighbour with the lowest potential, only among C_H1 neighbours when `leaf` is in
  // C_H1; ties go to the lower leaf id. kNone at the goal or where no neighbour is lower.
  std::int32_t nextCell(std::int32_t leaf) const noexcept;
  // Steepest descent from any leaf: the local channel S_G to the goal (empty if unreachable).
  std::vector<std::int32_t> localChannel(std::int32_t from) const;

  const PlanStats& stats() const noexcept { return stats_; }
  const HarmonicStats& harmonicStats() const noexcept { return hf_.stats(); }
  PlanStatus status() const noexcept { return status_; }
  // Why the last status is not Solved, in words for a person.
  const std::string& message() const noexcept { return message_; }

 private:
  PlanStatus finish(const Termination& stop, bool refactor, double decompose_ms);
  // finish(), and refined along the channel the rounds that refine the capped cells of the
  // cheapest route with capped cells passable first, then the model with them impassable.
  // refactor: the tree is new.
  PlanStatus settle(const Termination& stop, bool refactor, double decompose_ms);
  bool checkQuery(const Eigen::Vector3d& q, const char* what);
  // Decided cells with transparency at least Δ_obstacle, the init and goal cells, and the
  // undecided ones if asked (the refinement rounds' optimistic graph).
  // Rebuilds the cells that meet `changed` and settles the plan; `what` opens the message of a
  // query the change put in collision.
  PlanStatus rebuildFor(std::span<const Eigen::AlignedBox3d> changed, const char* what, const Termination& stop);
  std::vector<std::uint8_t> passableSet(bool undecided_passable = false) const;
  // Rounds from `source`: route with capped cells passable, refine its capped cells, until the
  // route holds none. Solved, or the status that cut them short; status_ is the caller's to set.
  // `held`: potentials by node (nodes keep their index when the tree is refined in place); the
  // route may end at any decided cell whose node has a finite one, not only at the goal.
  PlanStatus refineRounds(const Eigen::Vector3d& source, const Termination& stop, int& rounds, double& build_ms,
                          double& route_ms, const std::vector<double>* held = nullptr);
  // The cheapest route from `start` to the goal cell (or, with held potentials, to the nearest
  // decided cell that has one) over passable_ (centre distances, 1.5 times that into a capped
  // cell); fills `split` with its capped cells and their capped neighbours. False without a route.
  bool optimisticRoute(std::int32_t start, std::vector<std::int32_t>& split,
                       const std::vector<double>* held = nullptr) const;
  // The capped cells among `cells` and their neighbours, each once.
  void cappedAround(std::span<const std::int32_t> cells, std::vector<std::int32_t>& out) const;
  // Rounds cut short in settle(): the status, and a model emptied so that nothing stale is read.
  PlanStatus cutShort(PlanStatus r);
  // The classes, the channel and the stats from passable_ and potential_.
  PlanStatus describe(double decompose_ms, double hf_ms);

  CollisionChecker checker_;
  std::vector<std::unique_ptr<CollisionChecker>> workers_;  // more decomposition threads
  std::vector<CollisionChecker*> checkers_;                 // checker_ first, then the workers
  Decomposition dec_;
  HarmonicFunction hf_;  // the model's: capped cells impassable
  // The passable set it was factorised for, and the tree it was (a build, rebuild or refine
  // makes a new one): a goal move among the same cells only solves again.
  std::vector<std::uint8_t> factored_;
  std::uint64_t tree_ = 0, factored_tree_ = ~std::uint64_t{0};
  Eigen::Vector3d init_, goal_;
  Eigen::Vector3d orientation_ = Eigen::Vector3d::Zero();
  std::vector<std::uint8_t> passable_;
  std::vector<double> potential_;
  std::vector<CellClass> cls_;
  std::vector<std::int32_t> channel_;
  std::int32_t init_cell_ = Decomposition::kNone, goal_cell_ = Decomposition::kNone;
  PlanStats stats_;
  PlanStatus status_ = PlanStatus::Timeout;
  std::string message_ = "not solved yet";
  bool built_ = false;
  std::size_t settled_cells_ = 0;  // leaves when a plan last settled (refineAt's growth limit)
};

}  // namespace ariadne::planner
