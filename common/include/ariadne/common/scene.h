#pragma once
// A scene: C-space bounds of a translating robot, its shapes, the obstacles, the query and the
// planner parameters. Loaded from the Kautham-like XML of docs/scenes.md.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ariadne {

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
};

struct Shape {
  enum class Kind { Box, Sphere, Cylinder, Mesh };
  Kind kind = Kind::Box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          // box edge lengths
  double radius = 0.0;                                     // sphere, cylinder
  double length = 0.0;                                     // cylinder, along its z axis
  Mesh mesh;                                               // mesh, already scaled
  std::string source;                                      // mesh file as resolved, for messages
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // relative to the body
};

struct Body {
  std::string name;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // obstacles only; the robot's is q
  std::vector<Shape> shapes;
};

// How the 2^d-tree is refined (docs/planner.md): everywhere the cells are not homogeneous, down
// to max-depth (the full build); or, as the papers do, where the channel runs: a tree no deeper
// than coarse-depth, then the undecided cells on the cheapest route and their neighbours split,
// until the route holds none. Auto, the default: along the channel in 3-D, where the full tree
// grows eightfold a level; the full build in 2-D, where its cells cost less than the rounds.
enum class Refinement : std::uint8_t { Full, Channel, Auto };

// Every planner parameter, with the defaults documented in docs/planner.md.
struct PlannerParams {
  int max_depth = 8;               // deepest level of the 2^d-tree
  int min_depth = 2;               // cells shallower than this are always split
  int obstacle_depth = -1;         // cells with a forbidden centre are not split below this; -1 = max-depth - 1
  int samples_per_cell = 0;        // samples checked per cell before calling it homogeneous; 0 = 2^d
  double delta_obstacle = 1.0;     // cells with transparency below this are C_O
  double delta_acceptance = 1.0;   // channel cells with transparency at least this are C_H1
  std::string hf_method = "ldlt";  // see HarmonicMethod
  long max_cells = 4'000'000;      // refuse to grow the tree past this many cells
  Refinement refine = Refinement::Auto;
  int coarse_depth = -1;  // along the channel: the first tree's depth; -1 = min(max-depth, max(min-depth, 5))
  int refine_levels = 2;  // along the channel: levels a round takes the route's undecided cells down
};

struct Scene;
// The refinement a scene's planner uses: Auto resolved by the scene's dimension.
bool refinesAlongChannel(const Scene& scene) noexcept;

struct Scene {
  std::string name;
  std::string file;                              // where it was loaded from ("" when built in code)
  int dim = 2;                                   // 2: x,y at height z; 3: x,y,z
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  // C-space bounds (z = height in 2-D)
  Eigen::Vector3d hi = Eigen::Vector3d::Ones();
  Body robot;
  std::vector<Body> obstacles;
  Eigen::Vector3d init = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  PlannerParams planner;
  int query_line = 0;  // line of <query> in the file, for messages about init and goal

  // True when q lies inside the C-space bounds (closed box, axes < dim only).
  bool inBounds(const Eigen::Vector3d& q) const;
  // Side of the planner's deepest cells along the shortest axis: the finest passage it resolves.
  double finestCell() const;

  // What a user should know but that does not stop the scene (an open mesh, whose inside the
  // planner cannot certify), each naming its file and line; tools print them on stderr.
  std::vector<std::string> warnings;
};

// Parses a scene file. Throws InputError naming the file, the line and the problem.
Scene loadScene(const std::string& path);
// Parses scene XML held in memory; `origin` names it in messages and resolves mesh paths.
Scene parseScene(const std::string& xml, const std::string& origin);

// Loads an STL (ASCII or binary) or OBJ triangle mesh. Throws InputError.
Mesh loadMesh(const std::string& path, double scale);
// Whether a mesh bounds a solid: with its vertices welded by position, every edge is walked by
// its triangles as often in one direction as in the other (no boundary edge).
bool meshIsClosed(const Mesh& mesh);

// Largest max-depth accepted for a dimension: a full tree at that depth must fit in memory.
int maxSupportedDepth(int dim);

}  // namespace ariadne
