#pragma once
// The pieces CollisionChecker is made of: a robot or obstacle part (FCL's object beside its
// closed form and, for a mesh obstacle, its triangles), and the narrow phase between two parts,
// which hands FCL only what no closed form or GJK answers (a mesh robot). Private to common/.
#include <fcl/narrowphase/collision.h>

#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <vector>

#include "ariadne/common/scene.h"
#include "primitive_tests.h"
#include "triangle_tree.h"

namespace ariadne {

struct CollisionPart {
  std::unique_ptr<fcl::CollisionObjectd> object;
  Eigen::Isometry3d local;             // shape pose in its body
  Eigen::AlignedBox3d box;             // robot parts: box at q = 0; obstacles: world box
  bool aligned = false;                // an unrotated box: its bounding box is the shape itself
  primitive::Solid solid;              // the same shape in closed form, at the part's current pose
  bool fcl_placed = true;              // `object` is at solid.pose too (robot parts are placed lazily)
  std::unique_ptr<TriangleTree> mesh;  // a mesh obstacle's triangles, for the closed-form path
  // A point of the shape, in its own frame (a primitive's centre, a mesh's first vertex): a part
  // whose surface meets no surface of a closed mesh collides with it when this lies inside.
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();

  // FCL's object moved to the closed form's pose, for a query only FCL can answer.
  fcl::CollisionObjectd* fcl() {
    if (!fcl_placed && object) {
      object->setTransform(solid.pose);
      object->computeAABB();
      fcl_placed = true;
    }
    return object.get();
  }
};

// A primitive's closed-form description (kind None for meshes), grown by `grow` (and by grow_z
// along its local z), at pose `pose`.
primitive::Solid solidOf(const Shape& s, const Eigen::Isometry3d& pose, double grow = 0, double grow_z = 0);
// A mesh's connected pieces (triangles that share a vertex, vertices welded by exact position),
// each a mesh of its own; empty when the mesh is one piece or has more than `max_pieces`. A model
// that puts several solids in one file (Kautham's: a floor and the walls standing in it) reads as
// one surface whose parity is wrong where two solids overlap; its pieces each bound their own. A
// cavity's inward-facing shell stays with the piece it lies in (the hollow is outside both).
// Setup: allocates. Triangles must index existing vertices (makeGeometry checks).
std::vector<Mesh> meshPieces(const Mesh& m, std::size_t max_pieces);
// FCL's geometry of a shape. Throws InputError for a mesh FCL cannot build.
std::shared_ptr<fcl::CollisionGeometryd> makeGeometry(const Shape& s);

// Distance between two boxes (0 when they overlap).
double boxDistance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b);
// FCL's distance between two placed objects: 0 or negative when they overlap.
double pairDistance(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b);
// The same with the nearest points, world frame (on a, on b); false when they overlap.
bool pairNearest(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, double& distance, Eigen::Vector3d& on_a,
                 Eigen::Vector3d& on_b);
// FCL's boolean collision with its own GJK, into a result that keeps its contacts' capacity.
bool pairCollides(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, fcl::CollisionResultd& res);
// Whether robot part a meets obstacle part b. Allocation-free unless a is a mesh (FCL).
bool partsCollide(CollisionPart& a, CollisionPart& b, fcl::CollisionResultd& res);
// An unrotated box's world box, from its closed form.
Eigen::AlignedBox3d alignedBox(const primitive::Solid& b);
// The deepest of FCL's contacts between two placed objects (up to `contacts`), 0 when none.
double deepestContact(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, std::size_t contacts);

}  // namespace ariadne
