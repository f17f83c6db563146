#include "ariadne/common/collision.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/default_broadphase_callbacks.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <cmath>
#include <limits>

#include "ariadne/common/error.h"

namespace ariadne {
namespace {

using Geometry = std::shared_ptr<fcl::CollisionGeometryd>;  // FCL's own ownership model

Geometry makeGeometry(const Shape& s) {
  switch (s.kind) {
    case Shape::Kind::Box:
      return std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    case Shape::Kind::Sphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case Shape::Kind::Cylinder:
      return std::make_shared<fcl::Cylinderd>(s.radius, s.length);
    case Shape::Kind::Mesh: {
      auto m = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      std::vector<fcl::Triangle> tris;
      tris.reserve(s.mesh.triangles.size());
      const int n = static_cast<int>(s.mesh.vertices.size());
      for (const auto& t : s.mesh.triangles) {
        for (int k : t)
          if (k < 0 || k >= n) throw InputError(s.source, 0, "mesh triangle refers to a missing vertex");
        tris.emplace_back(t[0], t[1], t[2]);
      }
      if (m->beginModel() != fcl::BVH_OK || m->addSubModel(s.mesh.vertices, tris) != fcl::BVH_OK ||
          m->endModel() != fcl::BVH_OK)
        throw InputError(s.source, 0, "FCL could not build a BVH model of the mesh");
      m->computeLocalAABB();
      return m;
    }
  }
  return nullptr;
}

}  // namespace

struct CollisionChecker::Impl {
  struct Part {
    std::unique_ptr<fcl::CollisionObjectd> object;
    Eigen::Isometry3d local;  // shape pose in its body
  };
  std::vector<Part> robot;
  // Spheres inscribed in the robot's primitive parts: separating the robot needs separating
  // them, so their penetration depth bounds the robot's from below, and FCL computes it exactly
  // against boxes and spheres (its EPA depths for cylinders against thin boxes are far off).
  std::vector<Part> inner;
  std::vector<std::vector<Part>> obstacles;  // per body
  fcl::DynamicAABBTreeCollisionManagerd manager;
  size_t obstacle_objects = 0;

  void placeRobot(const Eigen::Vector3d& q) {
    for (auto& p : robot) {
      Eigen::Isometry3d T = p.local;
      T.translation() += q;
      p.object->setTransform(T);
      p.object->computeAABB();
    }
  }
  void placeInner(const Eigen::Vector3d& q) {
    for (auto& p : inner) {
      Eigen::Isometry3d T = p.local;
      T.translation() += q;
      p.object->setTransform(T);
      p.object->computeAABB();
    }
  }
};

CollisionChecker::CollisionChecker(const Scene& scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
  for (const auto& s : scene_.robot.shapes) {
    impl_->robot.push_back({std::make_unique<fcl::CollisionObjectd>(makeGeometry(s)), s.pose});
    double r = 0;
    if (s.kind == Shape::Kind::Sphere) r = s.radius;
    if (s.kind == Shape::Kind::Box) r = 0.5 * s.size.minCoeff();
    if (s.kind == Shape::Kind::Cylinder) r = std::min(s.radius, 0.5 * s.length);
    if (r > 0) impl_->inner.push_back({std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Sphered>(r)), s.pose});
  }
  std::vector<fcl::CollisionObjectd*> objs;
  for (const auto& body : scene_.obstacles) {
    auto& parts = impl_->obstacles.emplace_back();
    for (const auto& s : body.shapes) {
      auto o = std::make_unique<fcl::CollisionObjectd>(makeGeometry(s));
      o->setTransform(body.pose * s.pose);
      o->computeAABB();
      objs.push_back(o.get());
      parts.push_back({std::move(o), s.pose});
    }
  }
  impl_->obstacle_objects = objs.size();
  if (!objs.empty()) impl_->manager.registerObjects(objs);
  impl_->manager.setup();
}

CollisionChecker::~CollisionChecker() = default;

bool CollisionChecker::inCollision(const Eigen::Vector3d& qIn) {
  ++collision_queries_;
  if (impl_->obstacle_objects == 0) return false;
  Eigen::Vector3d q = qIn;
  if (scene_.dim == 2) q.z() = scene_.lo.z();
  impl_->placeRobot(q);
  for (auto& p : impl_->robot) {
    fcl::DefaultCollisionData<double> data;
    impl_->manager.collide(p.object.get(), &data, fcl::DefaultCollisionFunction);
    if (data.result.isCollision()) return true;
  }
  return false;
}

double CollisionChecker::clearance(const Eigen::Vector3d& qIn) {
  ++distance_queries_;
  if (impl_->obstacle_objects == 0) return std::numeric_limits<double>::infinity();
  Eigen::Vector3d q = qIn;
  if (scene_.dim == 2) q.z() = scene_.lo.z();
  impl_->placeRobot(q);
  double best = std::numeric_limits<double>::infinity();
  for (auto& p : impl_->robot) {
    fcl::DefaultDistanceData<double> data;
    impl_->manager.distance(p.object.get(), &data, fcl::DefaultDistanceFunction);
    best = std::min(best, data.result.min_distance);
  }
  // FCL reports overlap as 0 or a negative value depending on the pair; both mean "no clearance".
  return best > 0 ? best : 0.0;
}

namespace {

struct DepthSearch {
  double deepest = 0;
  bool primitivesOnly = false;
};

bool exactWithSphere(const fcl::CollisionObjectd* o) {
  const auto t = o->getNodeType();
  return t == fcl::GEOM_BOX || t == fcl::GEOM_SPHERE;
}

bool keepDeepest(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* d = static_cast<DepthSearch*>(data);
  if (d->primitivesOnly && (!exactWithSphere(a) || !exactWithSphere(b))) return false;
  fcl::CollisionRequestd req(d->primitivesOnly ? 1 : 16, true);
  fcl::CollisionResultd res;
  fcl::collide(a, b, req, res);
  for (size_t i = 0; i < res.numContacts(); ++i) d->deepest = std::max(d->deepest, res.getContact(i).penetration_depth);
  return false;  // visit every overlapping pair
}

}  // namespace

double CollisionChecker::penetration(const Eigen::Vector3d& qIn) {
  ++collision_queries_;
  if (impl_->obstacle_objects == 0) return 0.0;
  Eigen::Vector3d q = qIn;
  if (scene_.dim == 2) q.z() = scene_.lo.z();
  impl_->placeRobot(q);
  DepthSearch search;
  for (auto& p : impl_->robot) impl_->manager.collide(p.object.get(), &search, keepDeepest);
  return search.deepest;
}

double CollisionChecker::penetrationBound(const Eigen::Vector3d& qIn) {
  ++collision_queries_;
  if (impl_->obstacle_objects == 0) return 0.0;
  Eigen::Vector3d q = qIn;
  if (scene_.dim == 2) q.z() = scene_.lo.z();
  impl_->placeRobot(q);
  impl_->placeInner(q);
  DepthSearch search;
  search.primitivesOnly = true;
  for (auto& p : impl_->inner) impl_->manager.collide(p.object.get(), &search, keepDeepest);
  return std::isfinite(search.deepest) ? search.deepest : 0.0;
}

namespace {
Eigen::AlignedBox3d toBox(const fcl::AABBd& b) { return Eigen::AlignedBox3d(b.min_, b.max_); }
}  // namespace

Eigen::AlignedBox3d CollisionChecker::obstacleBox(size_t i) const {
  Eigen::AlignedBox3d box;
  for (const auto& p : impl_->obstacles.at(i)) box.extend(toBox(p.object->getAABB()));
  return box;
}

Eigen::AlignedBox3d CollisionChecker::robotBox() const {
  Eigen::AlignedBox3d box;
  for (const auto& p : impl_->robot) {
    // The geometry's local box, moved by the shape pose: 8 corners bound the rotated box.
    const auto& g = p.object->collisionGeometry();
    const fcl::AABBd& local = g->aabb_local;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? local.max_.x() : local.min_.x(), (c & 2) ? local.max_.y() : local.min_.y(),
                                   (c & 4) ? local.max_.z() : local.min_.z());
      box.extend(p.local * corner);
    }
  }
  return box;
}

Eigen::AlignedBox3d CollisionChecker::cObstacleBox(size_t i) const {
  const Eigen::AlignedBox3d o = obstacleBox(i), r = robotBox();
  return Eigen::AlignedBox3d(o.min() - r.max(), o.max() - r.min());
}

void CollisionChecker::setObstaclePose(size_t i, const Eigen::Isometry3d& pose) {
  if (i >= impl_->obstacles.size()) throw InputError(scene_.file, 0, "no obstacle with index " + std::to_string(i));
  scene_.obstacles[i].pose = pose;
  for (auto& p : impl_->obstacles[i]) {
    p.object->setTransform(pose * p.local);
    p.object->computeAABB();
  }
  impl_->manager.update();
}

}  // namespace ariadne
