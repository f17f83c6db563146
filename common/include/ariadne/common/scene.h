#pragma once
// A scene: the C-space of a robot that translates (R2, R3), also turns in its plane (SE2), or
// translates at one orientation at a time (SE3 slices); its bounds, the robot's shapes, the obstacles, the query and
// the planner parameters. Loaded from the Kautham-like XML of docs/scenes.md.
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
// until the route holds none. Auto, the default: along the channel in R3 and SE3, where the full
// tree grows eightfold a level; the full build in R2, where its cells cost less than the rounds,
// and in SE2, whose guidance needs the free headings beside the channel decided.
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

// The C-space's topology. R2: x,y at a fixed height; R3: x,y,z; SE2: x,y at a fixed height and
// the heading θ about z, periodic on [-π, π); SE3: x,y,z planned for one orientation at a time
// (a slice, as the second paper builds C-obstacles for the object's current orientation).
enum class Space : std::uint8_t { R2, R3, SE2, SE3 };
const char* toString(Space s) noexcept;

struct Scene;
// The refinement a scene's planner uses: Auto resolved by the scene's dimension.
bool refinesAlongChannel(const Scene& scene) noexcept;

struct Scene {
  std::string name;
  std::string file;                              // where it was loaded from ("" when built in code)
  Space space = Space::R2;                       // SE2, SE3 when asked; R2 and R3 follow dim (see topology())
  int dim = 2;                                   // C-space axes: 2 (R2), 3 (R3: x,y,z; SE2: x,y,θ)
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  // C-space bounds (R2: z = height; SE2: θ from -π)
  Eigen::Vector3d hi = Eigen::Vector3d::Ones();  // (SE2: θ to π)
  double height = 0.0;                           // SE2: the robot's z (R2 keeps it in lo.z, see planeZ())
  // SE2: C-space units per radian of heading. 1 (files, the planner): q.z is the heading in
  // radians. The guidance measures it as the arc its farthest point sweeps (headingInArc).
  double heading_scale = 1.0;
  // SE3: the query's orientations, roll pitch yaw (radians, R = Rz(yaw)·Ry(pitch)·Rx(roll)).
  Eigen::Vector3d init_rpy = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_rpy = Eigen::Vector3d::Zero();
  Body robot;
  std::vector<Body> obstacles;
  Eigen::Vector3d init = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  PlannerParams planner;
  int query_line = 0;  // line of <query> in the file, for messages about init and goal

  // True when q lies inside the C-space bounds (closed box, axes < dim only; any θ in SE2).
  bool inBounds(const Eigen::Vector3d& q) const;
  // The C-space: SE2 when asked for, else R2 or R3 by dim (a scene built in code may set dim only).
  Space topology() const noexcept {
    if (space == Space::SE2 || space == Space::SE3) return space;
    return dim == 3 ? Space::R3 : Space::R2;
  }
  // The robot's workspace stays in a plane (R2, SE2).
  bool planar() const noexcept { return topology() == Space::R2 || topology() == Space::SE2; }
  // The axes that translate the robot (SE2: x, y; else all dim).
  int translations() const noexcept { return topology() == Space::SE2 ? 2 : dim; }
  // The height a planar robot moves at.
  double planeZ() const noexcept { return topology() == Space::SE2 ? height : lo.z(); }
  // The axis that wraps around (θ in SE2), or -1.
  int periodicAxis() const noexcept { return space == Space::SE2 ? 2 : -1; }
  // Side of the planner's deepest cells along the shortest axis: the finest passage it resolves.
  double finestCell() const;

  // What a user should know but that does not stop the scene (an open mesh, whose inside the
  // planner cannot certify), each naming its file and line; tools print them on stderr.
  std::vector<std::string> warnings;
};

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadPerDeg = kPi / 180;

// θ brought into [-π, π).
double wrapAngle(double theta) noexcept;
// x brought into [lo, lo + period) (period > 0); a non-finite x as it is. Real-time safe.
double wrapInto(double x, double lo, double period) noexcept;
// q with its periodic coordinate wrapped (SE2: into [lo.z, lo.z + 2π·heading_scale), which is
// [-π, π) as loaded); unchanged otherwise.
Eigen::Vector3d wrapped(const Scene& scene, Eigen::Vector3d q) noexcept;
// The SE2 scene as the guidance measures it: the heading axis in units of the arc a point at
// `radius` from the turning axis sweeps (robotSwing(): a turn then moves no robot point farther
// than its length, as a translation does), unrolled from the heading `cut` (radians) once round,
// so that distances, stiffnesses and forces are metres and newtons on all three axes. init, goal
// and bounds follow. Throws std::invalid_argument for a scene that is not SE2 or a radius that is
// not positive.
Scene headingInArc(const Scene& scene, double radius, double cut);
// The rotation of roll pitch yaw (radians): Rz(yaw)·Ry(pitch)·Rx(roll), as the shapes' rpy.
Eigen::Matrix3d rpyRotation(const Eigen::Vector3d& rpy);
// The roll pitch yaw of a rotation, rpyRotation's inverse: pitch in [-π/2, π/2], roll and yaw in
// [-π, π]; at pitch ±π/2 (gimbal lock) roll and yaw turn about one axis, and how the turn is
// split between them is arbitrary (the rotation is exact). Real-time safe.
Eigen::Vector3d rpyOf(const Eigen::Matrix3d& R) noexcept;
// The largest distance of a robot point from what it turns about: in SE2 the z axis through the
// robot's origin (a turn by α moves no point farther than this times |α|), in SE3 the origin.
// 0 in R2 and R3.
double robotSwing(const Scene& scene);
// Refuses a scene whose space a tool cannot serve yet (InputError naming the file and the space):
// SE2 always; SE3 unless the tool guides the translations of init's orientation's slice.
void requireTranslation(const Scene& scene, const std::string& tool, bool slices = false);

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
