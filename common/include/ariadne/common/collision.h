#pragma once
// The one collision interface: the robot placed at configuration q (translated; in SE2 also
// turned by q.z() about z, in SE3 by the slice's orientation) against every obstacle,
// through FCL (primitives as FCL shapes, meshes as OBBRSS BVH models; a scan of bounding boxes
// picks the pairs FCL has to look at). The planner, the guidance code and the experiment runner all use it.
//
// Not thread-safe: a query moves the robot's FCL objects. Give each thread its own checker.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>

#include "ariadne/common/scene.h"

namespace ariadne {

class CollisionChecker {
 public:
  explicit CollisionChecker(const Scene& scene);
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  // True when the robot at q touches or overlaps an obstacle. In R2 q.z() is ignored (the
  // scene's height is used); in SE2 it is the heading θ.
  bool inCollision(const Eigen::Vector3d& q);
  // Euclidean distance from the robot at q to the nearest obstacle; 0 when in collision,
  // +infinity when the scene has no obstacle. Any motion that moves no robot point this far is
  // free (a translation shorter than this; in SE2 see robotSwing()).
  double clearance(const Eigen::Vector3d& q);
  // Setup, not the loop (FCL's distance query allocates): the pairs of a robot part and an
  // obstacle part nearer than `cap` at q, nearest first, at most `max` of them; each with its
  // distance and the unit direction of the robot's translation that increases it fastest, from
  // the nearest points (x, y only in a planar space; not a heading). Pairs that overlap at q are
  // left out. Returns how many were written to `out`.
  struct PartDistance {
    std::uint32_t pair = 0;  // robot part × obstacle parts + obstacle part
    double distance = 0;
    Eigen::Vector3d away = Eigen::Vector3d::Zero();
    bool convex = false;  // both are boxes, spheres or cylinders (a mesh piece may not be convex)
  };
  std::size_t nearParts(const Eigen::Vector3d& q, double cap, PartDistance* out, std::size_t max);
  // Whether every motion of q that moves no robot point as far as `radius` is free (Clear), q is free but an obstacle
  // is nearer than that (Near), or q itself collides (Colliding). Cheaper than clearance(): it
  // stops as soon as the answer is known and skips obstacles whose boxes are out of reach.
  enum class Proximity { Colliding, Near, Clear };
  Proximity proximity(const Eigen::Vector3d& q, double radius);
  // Deepest penetration of the robot at q into an obstacle (0 when free), from FCL contacts.
  double penetration(const Eigen::Vector3d& q);
  // A lower bound on the translation needed to free the robot at q: the largest penetration depth
  // of a sphere inscribed in a robot part into a box or sphere obstacle, which FCL computes
  // exactly, or into a mesh: the radius less the distance to the surface, or, with the centre
  // inside a closed mesh (ray parity), the radius plus that distance. Cylinder obstacles count as
  // 0 (FCL's EPA depth is unreliable for them). Any translation shorter than this stays in
  // collision.
  double penetrationBound(const Eigen::Vector3d& q);

  // Real-time safe (no allocation): until the next focus() or setObstaclePose(), queries whose
  // robot box, grown by their radius, stays within `reach` of the robot's box at q look only at
  // the obstacles near it instead of scanning all. Answers never change, only their cost: the
  // contact tick asks dozens of questions about one neighbourhood.
  void focus(const Eigen::Vector3d& q, double reach) noexcept;

  // World bounding box of obstacle i at its current pose, and of the robot at q = 0 (in SE3 at the
  // slice's orientation, in SE2 at heading 0).
  Eigen::AlignedBox3d obstacleBox(size_t i) const;
  Eigen::AlignedBox3d robotBox() const;
  // Half the robot's smallest extent along the scene's dim axes, scene metres.
  double robotRadius(int dim) const;
  // Box of configurations at which the robot's box can meet obstacle i's box: a superset of that
  // obstacle's C-obstacle (in SE2 the robot at any heading, θ's whole range).
  Eigen::AlignedBox3d cObstacleBox(size_t i) const;

  // Moves obstacle i (index into scene().obstacles) to a new body pose.
  void setObstaclePose(size_t i, const Eigen::Isometry3d& pose);
  // SE3: the orientation every query places the robot at (the slice; initially the query's
  // init_rpy). Setup: throws std::invalid_argument in another space or for a matrix that is not
  // a rotation.
  void setOrientation(const Eigen::Matrix3d& R);

  const Scene& scene() const { return scene_; }
  std::uint64_t collisionQueries() const { return collision_queries_; }
  std::uint64_t distanceQueries() const { return distance_queries_; }

 private:
  // The robot's pose at q: planar robots at the scene's height, SE2 turned by θ, SE3 by the
  // slice. A translation costs no rotation: R is set only when `turned`.
  struct Placement {
    Eigen::Vector3d t;
    Eigen::Matrix3d R;
    bool turned = false;
    Eigen::Vector3d operator*(const Eigen::Vector3d& p) const {
      return turned ? Eigen::Vector3d(R * p + t) : Eigen::Vector3d(p + t);
    }
  };
  Placement placed(const Eigen::Vector3d& q) const;

  struct Impl;
  Scene scene_;
  std::unique_ptr<Impl> impl_;
  std::uint64_t collision_queries_ = 0;
  std::uint64_t distance_queries_ = 0;
};

}  // namespace ariadne
