#include "ariadne/common/collision.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "ariadne/common/error.h"
#include "collision_parts.h"

namespace ariadne {

struct CollisionChecker::Impl {
  fcl::CollisionResultd result;  // reused by every boolean query (see pairCollides)
  using Part = CollisionPart;
  std::vector<Part> robot;
  // Spheres inscribed in the robot's primitive parts: separating the robot needs separating
  // them, so their penetration depth bounds the robot's from below, and FCL computes it exactly
  // against boxes and spheres (its EPA depths for cylinders against thin boxes are far off).
  std::vector<Part> inner;
  std::vector<double> inner_radius;  // of each inscribed sphere
  // Obstacle parts in one flat list; a scan of their boxes is the broadphase. For the scenes this
  // serves (tens to hundreds of parts) it is cheaper than FCL's tree, whose distance queries visit
  // many nodes, and it lets a threshold query stop at the first pair that decides it.
  std::vector<Part> obstacles;
  struct Box {
    double lo[3], hi[3];
  };
  std::vector<Box> boxes;                             // obstacles' world boxes, packed for the scan
  std::vector<std::uint8_t> sphere_exact;             // obstacle is a box or sphere: exact depth with a sphere
  std::vector<std::pair<size_t, size_t>> body_parts;  // per body: [first, last) in obstacles

  // A 2-D robot keeps its height: a part wholly above or below the heights it spans (a floor it
  // slides over) can never meet it, and would otherwise be the nearest obstacle everywhere, its
  // clearance the planner's and the wall penalty's, however far the walls.
  std::array<double, 2> robot_z{-INFINITY, INFINITY};  // 3-D: every height
  bool reachable(const Part& p) const {
    return !planar || (p.box.max().z() >= robot_z[0] && p.box.min().z() <= robot_z[1]);
  }
  void packBox(size_t k) {
    const auto& b = obstacles[k].box;
    const bool in = reachable(obstacles[k]);
    for (int a = 0; a < 3; ++a) {  // an unreachable part: an empty box the scan never meets
      boxes[k].lo[a] = in ? b.min()[a] : INFINITY;
      boxes[k].hi[a] = in ? b.max()[a] : -INFINITY;
    }
  }
  // Calls f(k, overlapping) for each obstacle whose box lies nearer than `reach` to [lo, hi]
  // (reach 0: boxes that touch or overlap). The scan avoids square roots and temporaries.
  // Within the focus (focus()), only the focused obstacles are looked at.
  template <class F>
  bool forNear(const Eigen::AlignedBox3d& b, double reach, F&& f) const {
    const double r2 = reach * reach;
    const double* lo = b.min().data();
    const double* hi = b.max().data();
    const bool focused = focus_valid && focusHolds(b, reach);
    const size_t n = focused ? focus_count : boxes.size();
    for (size_t i = 0; i < n; ++i) {
      const size_t k = focused ? focus[i] : i;
      const Box& o = boxes[k];
      double d2 = 0;
      bool out = false;
      for (int a = 0; a < 3; ++a) {
        const double g = std::max(o.lo[a] - hi[a], lo[a] - o.hi[a]);
        if (g > reach) {
          out = true;
          break;
        }
        if (g > 0) d2 += g * g;
      }
      if (out || (reach > 0 ? d2 >= r2 : d2 > 0)) continue;
      if (f(k, d2 == 0)) return true;  // f asks to stop
    }
    return false;
  }
  // The focus: the obstacles whose boxes meet focus_box, for queries that stay inside it. Sized
  // at construction, so that focusing allocates nothing.
  std::vector<std::uint32_t> focus;
  size_t focus_count = 0;
  Box focus_box{};
  bool focus_valid = false;
  bool focusHolds(const Eigen::AlignedBox3d& b, double reach) const {
    for (int a = 0; a < 3; ++a)
      if (b.min()[a] - reach < focus_box.lo[a] || b.max()[a] + reach > focus_box.hi[a]) return false;
    return true;
  }
  void setFocus(const Eigen::AlignedBox3d& b) {
    focus_valid = false;  // the scan below looks at every obstacle
    focus_count = 0;
    forNear(b, 0.0, [&](size_t k, bool) {
      focus[focus_count++] = static_cast<std::uint32_t>(k);
      return false;
    });
    for (int a = 0; a < 3; ++a) {
      focus_box.lo[a] = b.min()[a];
      focus_box.hi[a] = b.max()[a];
    }
    focus_valid = true;
  }

  std::vector<Shape> robot_shapes;
  bool planar = false;  // R2, SE2: the robot keeps its height, plane_z
  bool turns = false;   // SE2: q.z() is the heading
  double plane_z = 0;
  double swing = 0;                                   // SE2: robotSwing()
  static constexpr std::size_t kMaxMeshPieces = 256;  // more stay one part: the scan is linear in parts
  // Per radius asked for: each robot part grown to contain its sweep over every translation
  // shorter than the radius (null where no primitive does, e.g. meshes). A collision test of the
  // grown part is far cheaper than a distance query and answers the same question.
  std::vector<std::pair<double, std::vector<Part>>> grown;

  static Eigen::AlignedBox3d boxOf(const fcl::CollisionObjectd& o) {
    const fcl::AABBd& b = o.getAABB();
    return Eigen::AlignedBox3d(b.min_, b.max_);
  }
  // Moves the parts' closed forms to the placement (a translation unless turned); FCL's objects
  // follow when a query needs them (fcl()).
  static void place(std::vector<Part>& parts, const Placement& at) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (at.turned) {
      T.linear() = at.R;
      T.translation() = at.t;
    }
    for (auto& p : parts) {
      if (!p.object) continue;
      if (at.turned) p.solid.setPose(T * p.local);
      else p.solid.moveTo(p.local.translation() + at.t);
      p.fcl_placed = false;
    }
  }
  static void placeFcl(std::vector<Part>& parts, const Placement& at) {
    place(parts, at);
    for (auto& p : parts) p.fcl();
  }
  // A robot part's world box at the placement, from its box at q = 0: shifted, or that box turned
  // (a superset of the part's own box at the turned pose).
  static Eigen::AlignedBox3d boxAt(const Part& r, const Placement& at) {
    if (!at.turned) return Eigen::AlignedBox3d(r.box.min() + at.t, r.box.max() + at.t);
    const Eigen::Vector3d c = at * r.box.center();
    const Eigen::Vector3d h = at.R.cwiseAbs() * (0.5 * r.box.sizes());
    return Eigen::AlignedBox3d(c - h, c + h);
  }

  std::vector<Part>& grownParts(double radius) {
    if (last_grown < grown.size() && grown[last_grown].first == radius) return grown[last_grown].second;
    for (size_t i = 0; i < grown.size(); ++i)
      if (grown[i].first == radius) {
        last_grown = i;
        return grown[i].second;
      }
    std::vector<Part> parts;
    for (const Shape& s : robot_shapes) {
      // In 2-D translations stay in the x,y plane: an upright part grows sideways only.
      const bool upright = s.pose.linear().col(2).isApprox(Eigen::Vector3d::UnitZ());
      const double grow_z = (planar && upright) ? 0.0 : radius;
      std::shared_ptr<fcl::CollisionGeometryd> g;
      if (s.kind == Shape::Kind::Sphere) g = std::make_shared<fcl::Sphered>(s.radius + radius);
      if (s.kind == Shape::Kind::Box)
        g = std::make_shared<fcl::Boxd>(s.size.x() + 2 * radius, s.size.y() + 2 * radius, s.size.z() + 2 * grow_z);
      if (s.kind == Shape::Kind::Cylinder)
        g = std::make_shared<fcl::Cylinderd>(s.radius + radius, s.length + 2 * grow_z);
      Part p;
      p.object = g ? std::make_unique<fcl::CollisionObjectd>(g) : nullptr;
      p.local = s.pose;
      p.aligned = s.kind == Shape::Kind::Box && s.pose.linear().isIdentity(1e-12);
      if (g) p.solid = solidOf(s, s.pose, radius, grow_z);
      parts.push_back(std::move(p));
    }
    grown.emplace_back(radius, std::move(parts));
    last_grown = grown.size() - 1;
    return grown.back().second;
  }
  size_t last_grown = 0;  // the radius asked for last: a tick asks the same few again and again
};

CollisionChecker::CollisionChecker(const Scene& scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
  auto robotPart = [](std::shared_ptr<fcl::CollisionGeometryd> g, const Eigen::Isometry3d& local) {
    Impl::Part p;
    p.object = std::make_unique<fcl::CollisionObjectd>(std::move(g));
    p.local = local;
    p.solid.setPose(local);
    p.object->setTransform(local);
    p.object->computeAABB();
    p.box = Impl::boxOf(*p.object);
    return p;
  };
  impl_->robot_shapes = scene_.robot.shapes;
  impl_->planar = scene_.planar();
  impl_->turns = scene_.topology() == Space::SE2;
  impl_->plane_z = scene_.planeZ();
  impl_->swing = robotSwing(scene_);
  auto unrotatedBox = [](const Shape& s, const Eigen::Isometry3d& pose) {
    return s.kind == Shape::Kind::Box && pose.linear().isIdentity(1e-12);
  };
  for (const auto& s : scene_.robot.shapes) {
    impl_->robot.push_back(robotPart(makeGeometry(s), s.pose));
    if (s.kind == Shape::Kind::Mesh && !s.mesh.vertices.empty()) {
      auto& part = impl_->robot.back();
      part.anchor = s.mesh.vertices.front();
      part.box.setEmpty();  // exact, where FCL's is a sphere's
      for (const auto& v : s.mesh.vertices) part.box.extend(s.pose * v);
    }
    impl_->robot.back().aligned = unrotatedBox(s, s.pose);
    impl_->robot.back().solid = solidOf(s, s.pose);
    double r = 0;
    if (s.kind == Shape::Kind::Sphere) r = s.radius;
    if (s.kind == Shape::Kind::Box) r = 0.5 * s.size.minCoeff();
    if (s.kind == Shape::Kind::Cylinder) r = std::min(s.radius, 0.5 * s.length);
    if (r > 0) {
      impl_->inner.push_back(robotPart(std::make_shared<fcl::Sphered>(r), s.pose));
      impl_->inner_radius.push_back(r);
    }
  }
  const Eigen::AlignedBox3d rb = robotBox();
  impl_->robot_z = {rb.min().z() + scene_.planeZ(), rb.max().z() + scene_.planeZ()};
  auto addPart = [&](const Shape& s, const Body& body) {
    Impl::Part p;
    p.object = std::make_unique<fcl::CollisionObjectd>(makeGeometry(s));
    p.local = s.pose;
    p.aligned = unrotatedBox(s, body.pose * s.pose);
    p.solid = solidOf(s, body.pose * s.pose);
    p.object->setTransform(body.pose * s.pose);
    p.object->computeAABB();
    p.box = Impl::boxOf(*p.object);
    if (s.kind == Shape::Kind::Mesh) {
      p.mesh = std::make_unique<TriangleTree>();
      p.mesh->build(s.mesh.vertices, s.mesh.triangles, body.pose * s.pose);
      p.box = p.mesh->bounds();
    }
    impl_->sphere_exact.push_back(s.kind == Shape::Kind::Box || s.kind == Shape::Kind::Sphere);
    impl_->obstacles.push_back(std::move(p));
    impl_->boxes.emplace_back();
    impl_->packBox(impl_->obstacles.size() - 1);
  };
  for (const auto& body : scene_.obstacles) {
    const size_t first = impl_->obstacles.size();
    for (const auto& s : body.shapes) {
      if (s.kind != Shape::Kind::Mesh) {
        addPart(s, body);
        continue;
      }
      auto pieces = meshPieces(s.mesh, Impl::kMaxMeshPieces);
      if (pieces.empty()) addPart(s, body);
      for (auto& m : pieces) {
        Shape piece;
        piece.kind = s.kind;
        piece.source = s.source;
        piece.pose = s.pose;
        piece.mesh = std::move(m);
        addPart(piece, body);
      }
    }
    impl_->body_parts.emplace_back(first, impl_->obstacles.size());
  }
  impl_->focus.resize(impl_->obstacles.size());
  // A first hit gives the reused result its contact capacity here, not on the loop's first contact.
  if (!impl_->robot.empty()) pairCollides(impl_->robot[0].object.get(), impl_->robot[0].object.get(), impl_->result);
}

CollisionChecker::~CollisionChecker() = default;

double CollisionChecker::robotRadius(int dim) const {
  const Eigen::AlignedBox3d rb = robotBox();
  double radius = std::numeric_limits<double>::infinity();
  for (int a = 0; a < dim; ++a) radius = std::min(radius, rb.sizes()[a] / 2);
  return radius;
}

CollisionChecker::Placement CollisionChecker::placed(const Eigen::Vector3d& q) const {
  Placement at;
  at.t = q;
  at.turned = impl_->turns;
  if (at.turned) at.R = Eigen::AngleAxisd(q.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (impl_->planar) at.t.z() = impl_->plane_z;
  return at;
}

bool CollisionChecker::inCollision(const Eigen::Vector3d& qIn) {
  ++collision_queries_;
  const Placement at = placed(qIn);
  bool placedYet = false;
  for (auto& r : impl_->robot) {
    const Eigen::AlignedBox3d rb = Impl::boxAt(r, at);
    if (impl_->forNear(rb, 0.0, [&](size_t k, bool) {
          if (!placedYet) {
            Impl::place(impl_->robot, at);
            placedYet = true;
          }
          const auto& o = impl_->obstacles[k];
          // Two unrotated boxes whose bounding boxes touch do collide: no narrow phase needed.
          return (r.aligned && !at.turned && o.aligned) || partsCollide(r, impl_->obstacles[k], impl_->result);
        }))
      return true;
  }
  return false;
}

double CollisionChecker::clearance(const Eigen::Vector3d& qIn) {
  ++distance_queries_;
  const Placement at = placed(qIn);
  Impl::placeFcl(impl_->robot, at);
  double best = std::numeric_limits<double>::infinity();
  for (auto& r : impl_->robot) {
    const Eigen::AlignedBox3d rb = Impl::boxAt(r, at);
    for (auto& o : impl_->obstacles) {
      if (!impl_->reachable(o) || boxDistance(rb, o.box) >= best) continue;  // cannot be nearer than the best
      best = std::min(best, pairDistance(r.object.get(), o.object.get()));
      if (best <= 0) return 0.0;
    }
  }
  return best;
}

CollisionChecker::Proximity CollisionChecker::proximity(const Eigen::Vector3d& qIn, double radius) {
  ++distance_queries_;
  const Placement at = placed(qIn);
  auto& grown = impl_->grownParts(radius);
  bool placedYet = false, near = false, colliding = false;
  for (size_t i = 0; i < impl_->robot.size() && !colliding; ++i) {
    auto& r = impl_->robot[i];
    auto& g = grown[i];
    const Eigen::AlignedBox3d rb = Impl::boxAt(r, at);
    // Pairs whose boxes are `radius` apart or more cannot spoil the certificate.
    impl_->forNear(rb, radius, [&](size_t k, bool overlapping) {
      if (!placedYet) {
        Impl::place(impl_->robot, at);
        Impl::place(grown, at);
        placedYet = true;
      }
      const auto& part = impl_->obstacles[k];
      auto* o = part.object.get();
      const bool boxes = r.aligned && !at.turned && part.aligned;  // unrotated boxes: their bounding boxes decide
      if (overlapping && (boxes || partsCollide(r, impl_->obstacles[k], impl_->result))) return colliding = true;
      // Once one pair is nearer than radius, only a collision can still change the answer.
      if (!near) {
        if (boxes && g.object) near = alignedBox(g.solid).intersects(part.box);
        else near = g.object ? partsCollide(g, impl_->obstacles[k], impl_->result) : pairDistance(r.fcl(), o) < radius;
      }
      return false;
    });
  }
  return colliding ? Proximity::Colliding : near ? Proximity::Near : Proximity::Clear;
}

double CollisionChecker::penetration(const Eigen::Vector3d& qIn) {
  ++collision_queries_;
  const Placement at = placed(qIn);
  Impl::placeFcl(impl_->robot, at);
  double deepest = 0;
  for (auto& r : impl_->robot)
    for (auto& o : impl_->obstacles)
      if (impl_->reachable(o) && r.object->getAABB().overlap(o.object->getAABB()))
        deepest = std::max(deepest, deepestContact(r.object.get(), o.object.get(), 16));
  return deepest;
}

double CollisionChecker::penetrationBound(const Eigen::Vector3d& qIn) {
  ++collision_queries_;
  const Placement at = placed(qIn);
  bool placedYet = false;
  double deepest = 0;
  for (size_t i = 0; i < impl_->inner.size(); ++i) {
    auto& r = impl_->inner[i];
    const Eigen::AlignedBox3d rb = Impl::boxAt(r, at);
    impl_->forNear(rb, 0.0, [&](size_t k, bool) {
      // A mesh: a surface point within the sphere's radius ρ of its centre, s away, stays inside
      // it for any shorter move than ρ - s; inside a closed mesh, the centre is s deep and the
      // sphere ρ + s.
      if (const TriangleTree* mesh = impl_->obstacles[k].mesh.get()) {
        const Eigen::Vector3d c = at * r.local.translation();
        const double rho = impl_->inner_radius[i];
        if (mesh->closed() && mesh->contains(c)) deepest = std::max(deepest, rho + mesh->distance(c, INFINITY));
        else deepest = std::max(deepest, rho - mesh->distance(c, rho));
        return false;
      }
      if (!impl_->sphere_exact[k]) return false;
      if (!placedYet) {
        Impl::placeFcl(impl_->inner, at);
        placedYet = true;
      }
      deepest = std::max(deepest, deepestContact(r.object.get(), impl_->obstacles[k].object.get(), 1));
      return false;
    });
  }
  return deepest;
}

Eigen::AlignedBox3d CollisionChecker::obstacleBox(size_t i) const {
  Eigen::AlignedBox3d box;
  const auto [first, last] = impl_->body_parts.at(i);
  for (size_t k = first; k < last; ++k) box.extend(impl_->obstacles[k].box);
  return box;
}

Eigen::AlignedBox3d CollisionChecker::robotBox() const {
  Eigen::AlignedBox3d box;
  for (const auto& p : impl_->robot) box.extend(p.box);
  return box;
}

Eigen::AlignedBox3d CollisionChecker::cObstacleBox(size_t i) const {
  const Eigen::AlignedBox3d o = obstacleBox(i), r = robotBox();
  Eigen::AlignedBox3d c(o.min() - r.max(), o.max() - r.min());
  if (scene_.topology() == Space::SE2) {  // the robot at any heading lies within its swing of q
    const double s = impl_->swing;
    c.min().head<2>() = o.min().head<2>() - Eigen::Vector2d::Constant(s);
    c.max().head<2>() = o.max().head<2>() + Eigen::Vector2d::Constant(s);
    c.min().z() = scene_.lo.z();
    c.max().z() = scene_.hi.z();
  }
  return c;
}

void CollisionChecker::setObstaclePose(size_t i, const Eigen::Isometry3d& pose) {
  if (i >= impl_->body_parts.size()) throw InputError(scene_.file, 0, "no obstacle with index " + std::to_string(i));
  scene_.obstacles[i].pose = pose;
  const auto [first, last] = impl_->body_parts[i];
  for (size_t k = first; k < last; ++k) {
    auto& p = impl_->obstacles[k];
    p.object->setTransform(pose * p.local);
    p.object->computeAABB();
    p.solid.setPose(pose * p.local);
    if (p.mesh) p.mesh->setPose(pose * p.local);
    p.box = p.mesh ? p.mesh->bounds() : Impl::boxOf(*p.object);
    p.aligned = p.object->getNodeType() == fcl::GEOM_BOX && (pose * p.local).linear().isIdentity(1e-12);
    impl_->packBox(k);
  }
  impl_->focus_valid = false;  // the boxes it was made of moved
}

void CollisionChecker::focus(const Eigen::Vector3d& q, double reach) noexcept {
  const Placement placement = placed(q);
  const Eigen::Vector3d at = placement.t;
  Eigen::AlignedBox3d b = robotBox();
  if (placement.turned) {  // any heading: queries nearby may turn the robot
    b.min().head<2>() = Eigen::Vector2d::Constant(-impl_->swing);
    b.max().head<2>() = Eigen::Vector2d::Constant(impl_->swing);
  }
  b = Eigen::AlignedBox3d(b.min() + at - Eigen::Vector3d::Constant(reach),
                          b.max() + at + Eigen::Vector3d::Constant(reach));
  impl_->setFocus(b);
}

}  // namespace ariadne
