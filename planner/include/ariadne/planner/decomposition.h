#pragma once
// Hierarchical 2^d-tree decomposition of the C-space (Kautham planner, section II).
// Cells group the samples of the deterministic sequence. A cell is a free leaf as soon as the
// FCL clearance at its centre covers its circumscribed ball, and an obstacle leaf as soon as the
// penetration depth there does (certificates, as in Rosell, Vázquez and Pérez, IROS 2007, not
// guesses from a few samples); otherwise it is split, down to max-depth (obstacle-depth, one level
// less by default, when its centre is forbidden), where its transparency
// is the share of free probes (the centre and the cell's samples) among those checked. Checks are
// lazy: a sample is checked only while its answer can still change the cell's class.
// In SE2 the third axis is the heading θ: periodic (the cells at -π and π are neighbours), and a
// cell's reach (how far its configurations move a robot point from where its centre puts it)
// counts the turn: half its x,y diagonal plus the robot's swing times half its θ side.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "ariadne/common/cell.h"
#include "ariadne/common/collision.h"
#include "ariadne/common/scene.h"
#include "ariadne/planner/sdk.h"
#include "ariadne/planner/termination.h"

namespace ariadne::planner {

struct DecompositionStats {
  std::uint64_t distance_queries = 0;   // clearance and penetration queries at cell centres
  std::uint64_t collision_queries = 0;  // samples checked
  std::uint64_t samples_checked = 0;    // samples whose state is known (checked or inherited)
  std::uint64_t cells_reused = 0;       // cells copied unchanged by a warm rebuild
};

class Decomposition {
 public:
  static constexpr std::int32_t kNone = -1;

  struct Node {
    std::array<std::uint32_t, 3> idx{};  // per-axis index at this level
    std::int32_t first_child = kNone;    // children are contiguous, 2^d of them
    std::int32_t parent = kNone;
    std::int32_t leaf = kNone;  // dense leaf id, for leaves
    std::uint64_t probed = 0;   // bit j: sample j of this cell is known
    std::uint64_t free = 0;     // bit j: sample j is free
    std::int8_t centre = -1;    // the centre probe: -1 not checked, 0 collides, 1 free
    std::uint8_t level = 0;
    bool certified = false;  // whole cell proven free by clearance
    bool blocked = false;    // whole cell proven forbidden by penetration depth
    std::uint8_t cap = 0;    // the deepest level this cell may be split to (its parent's)
    bool capped = false;     // a leaf only because of its cap: undecided, it would be split
  };

  explicit Decomposition(const Scene& scene);

  // Builds the tree from scratch. One thread per checker (each thread needs its own: a checker
  // is not thread-safe); the tree is the same whatever their number.
  // depth: no cell is split below it (-1: max-depth, the full build); cells it stops are capped.
  PlanStatus build(std::span<CollisionChecker* const> checkers, const Termination& stop, int depth = -1);
  PlanStatus build(CollisionChecker& checker, const Termination& stop) {
    CollisionChecker* one[] = {&checker};
    return build(one, stop);
  }
  // Lets these capped leaves go `levels` levels deeper (at most to max-depth), and grows them;
  // every other cell stays as it is, with its leaf id. Each refined leaf's id goes to the first
  // leaf below it, the others are appended. Cut short (a status other than Solved), the tree
  // stays as it was.
  PlanStatus refine(std::span<CollisionChecker* const> checkers, std::span<const std::int32_t> leaves,
                    const Termination& stop, int levels = 1);
  // Rebuilds after a change confined to the `changed` C-space boxes: cells whose circumscribed
  // ball misses every one are copied from the current tree without a query.
  PlanStatus rebuild(std::span<CollisionChecker* const> checkers, std::span<const Eigen::AlignedBox3d> changed,
                     const Termination& stop);

  int dim() const noexcept { return dim_; }
  int maxDepth() const noexcept { return max_depth_; }
  int samplesPerCell() const noexcept { return samples_per_cell_; }
  std::size_t nodeCount() const noexcept { return nodes_.size(); }
  std::size_t leafCount() const noexcept { return leaf_node_.size(); }
  const Node& node(std::int32_t n) const { return nodes_[static_cast<std::size_t>(n)]; }
  const Node& leafNode(std::int32_t leaf) const { return nodes_[static_cast<std::size_t>(leaf_node_[leaf])]; }
  // The leaf's node: refine() keeps every node's index, so it names the same cell across it.
  std::int32_t leafNodeIndex(std::int32_t leaf) const { return leaf_node_[static_cast<std::size_t>(leaf)]; }

  // Geometry of a leaf (potential and class are filled in by the planner).
  Eigen::Vector3d centre(std::int32_t leaf) const;
  Eigen::Vector3d size(std::int32_t leaf) const;
  double transparency(std::int32_t leaf) const;
  Cell cell(std::int32_t leaf) const;

  // The leaf containing q (closed boxes; ties go to the higher index; θ wrapped in SE2), kNone
  // outside the bounds.
  std::int32_t locate(const Eigen::Vector3d& q) const noexcept;
  // The C-space distance the planner's routes are measured in: Euclidean in R2 and R3; in SE2 the
  // x,y distance and the shorter turn times the robot's swing (the farthest point's arc).
  double distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const noexcept;
  // The axis that wraps around (θ in SE2), or -1.
  int periodicAxis() const noexcept { return periodic_; }
  // Leaves sharing part of a face with `leaf`, whatever their size, and the conductance of each
  // shared face (area / distance between centres along the face normal).
  std::span<const std::int32_t> neighbours(std::int32_t leaf) const noexcept;
  std::span<const double> conductances(std::int32_t leaf) const noexcept;
  // Conductance of the part of the leaf's boundary on the C-space border.
  double borderConductance(std::int32_t leaf) const noexcept { return border_[leaf]; }

  const DecompositionStats& stats() const noexcept { return stats_; }
  std::size_t memoryBytes() const noexcept;

 private:
  enum class Fate { Split, Leaf };
  Fate classify(Node& n, CollisionChecker& checker, DecompositionStats& stats) const;
  bool sampleFree(Node& n, int j, CollisionChecker& checker, DecompositionStats& stats) const;
  void inherit(const Node& parent, unsigned child, Node& c) const;
  Eigen::Vector3d nodeCentre(const Node& n) const;
  Eigen::Vector3d nodeSize(int level) const;  // from level_size_
  Eigen::Vector3d levelSize(int level) const;
  double halfDiagonal(int level) const;
  // Farthest a configuration of a cell at this level moves a robot point from the centre's pose:
  // the half-diagonal, or in SE2 the x,y half-diagonal plus swing × half the θ side.
  double reach(int level) const;
  PlanStatus grow(std::span<CollisionChecker* const> checkers, const Termination& stop, const Decomposition* previous,
                  std::span<const Eigen::AlignedBox3d> changed);
  // Classifies and splits level by level from `frontier` (node, matching node of `previous` or
  // kNone), appending children; the graph is left to the caller.
  PlanStatus growFrontier(std::span<CollisionChecker* const> checkers, const Termination& stop,
                          std::vector<std::pair<std::int32_t, std::int32_t>> frontier, const Decomposition* previous,
                          std::span<const Eigen::AlignedBox3d> changed);
  // The deepest node that holds cell (level, idx), searched from `from`'s lowest ancestor that
  // also holds it: neighbours are found in the tree, not by scanning a grid.
  std::int32_t findNode(std::int32_t from, int level, const std::array<std::uint32_t, 3>& idx) const noexcept;
  void gatherFace(std::int32_t n, int axis, unsigned side, std::vector<std::int32_t>& out) const;
  void buildGraph();
  // After refine(): the graph updated for the leaves now below these nodes (each a leaf before
  // it) and their neighbours; every other leaf keeps its id and its faces.
  void updateGraph(std::span<const std::int32_t> refined);
  // Appends the leaf's faces (neighbour, conductance) and returns its border conductance.
  double faces(std::int32_t leaf, std::vector<std::int32_t>& adj, std::vector<double>& cond,
               std::vector<std::int32_t>& face) const;

  int dim_;
  int periodic_;  // the wrapping axis, or -1
  double swing_;  // SE2: robotSwing(); 0 otherwise
  Eigen::Vector3d lo_, hi_;
  int max_depth_, min_depth_, obstacle_depth_, samples_per_cell_, lattice_level_;
  long max_cells_;
  double delta_obstacle_;
  SdkSequence sdk_;
  std::uint8_t root_cap_ = 0;                // the last build's depth
  std::vector<Eigen::Vector3d> level_size_;  // a cell's size at each level down to max-depth

  std::vector<Node> nodes_;
  std::vector<std::int32_t> leaf_node_;
  std::vector<std::int32_t> adj_offset_, adj_;
  std::vector<double> cond_, border_;
  DecompositionStats stats_;
};

}  // namespace ariadne::planner
