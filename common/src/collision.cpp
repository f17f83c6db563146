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
#include "collision_impl.h"

namespace ariadne {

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
  impl_->heading_scale = scene_.heading_scale;
  impl_->sliced = scene_.topology() == Space::SE3;
  impl_->plane_z = scene_.planeZ();
  if (impl_->sliced) setOrientation(rpyRotation(scene_.init_rpy));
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
  for (const auto& p : impl_->robot)  // a box turned about z stays within its corners' circle
    impl_->turned_reach = std::max(impl_->turned_reach,
                                   p.box.center().head<2>().norm() + 0.5 * p.box.sizes().head<2>().norm());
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

CollisionChecker::Placement CollisionChecker::placed(const Eigen::Vector3d& q) const {
  Placement at;
  at.t = q;
  at.turned = impl_->turns || impl_->sliced;
  if (impl_->turns) at.R = Eigen::AngleAxisd(q.z() / impl_->heading_scale, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  else if (impl_->sliced) at.R = impl_->slice;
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

std::size_t CollisionChecker::nearParts(const Eigen::Vector3d& qIn, double cap, PartDistance* out, std::size_t max) {
  ++distance_queries_;
  if (max == 0) return 0;
  const Placement at = placed(qIn);
  Impl::placeFcl(impl_->robot, at);
  const auto parts = static_cast<std::uint32_t>(impl_->obstacles.size());
  std::size_t n = 0;
  for (std::uint32_t i = 0; i < impl_->robot.size(); ++i) {
    auto& r = impl_->robot[i];
    const Eigen::AlignedBox3d rb = Impl::boxAt(r, at);
    for (std::uint32_t k = 0; k < parts; ++k) {
      auto& o = impl_->obstacles[k];
      if (!impl_->reachable(o)) continue;
      const double box = boxDistance(rb, o.box);  // no nearer than this: skip the pairs that cannot count
      if (box >= cap || (n == max && box >= out[n - 1].distance)) continue;
      PartDistance p;
      p.pair = i * parts + k;
      p.convex = r.solid.kind != primitive::Kind::None && o.solid.kind != primitive::Kind::None;
      Eigen::Vector3d on_r, on_o;
      if (!pairNearest(r.object.get(), o.object.get(), p.distance, on_r, on_o) || p.distance >= cap) continue;
      p.away = on_r - on_o;
      if (impl_->planar) p.away.z() = 0;
      if (!(p.away.norm() > 1e-12) || !p.away.allFinite()) continue;
      p.away.normalize();
      // Insert by distance, dropping the farthest beyond max.
      std::size_t j = std::min(n, max - 1);
      if (n == max && out[j].distance <= p.distance) continue;
      while (j > 0 && out[j - 1].distance > p.distance) {
        out[j] = out[j - 1];
        --j;
      }
      out[j] = p;
      n = std::min(n + 1, max);
    }
  }
  return n;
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

}  // namespace ariadne
