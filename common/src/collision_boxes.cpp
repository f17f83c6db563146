// CollisionChecker's bookkeeping: the obstacles' and the robot's boxes, obstacle poses, the focus.
#include <limits>

#include "ariadne/common/error.h"
#include "collision_impl.h"

namespace ariadne {

double CollisionChecker::robotRadius(int dim) const {
  const Eigen::AlignedBox3d rb = robotBox();
  double radius = std::numeric_limits<double>::infinity();
  for (int a = 0; a < dim; ++a) radius = std::min(radius, rb.sizes()[a] / 2);
  return radius;
}

Eigen::AlignedBox3d CollisionChecker::obstacleBox(size_t i) const {
  Eigen::AlignedBox3d box;
  const auto [first, last] = impl_->body_parts.at(i);
  for (size_t k = first; k < last; ++k) box.extend(impl_->obstacles[k].box);
  return box;
}

Eigen::AlignedBox3d CollisionChecker::robotBox() const {
  Eigen::AlignedBox3d box;
  Placement slice;
  slice.t.setZero();
  slice.R = impl_->slice;
  slice.turned = impl_->sliced;
  for (const auto& p : impl_->robot) box.extend(Impl::boxAt(p, slice));
  return box;
}

void CollisionChecker::setOrientation(const Eigen::Matrix3d& R) {
  if (scene_.topology() != Space::SE3)
    throw std::invalid_argument("setOrientation: only an SE3 scene's robot is planned at an orientation");
  if (!R.allFinite() || !(R * R.transpose()).isIdentity(1e-9) || !(R.determinant() > 0))
    throw std::invalid_argument("setOrientation: not a rotation");
  impl_->slice = R;
  impl_->focus_valid = false;  // its boxes were the robot's at the old orientation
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
  if (impl_->turns) {  // any heading: queries nearby may turn the robot
    b.min().head<2>() = Eigen::Vector2d::Constant(-impl_->turned_reach);
    b.max().head<2>() = Eigen::Vector2d::Constant(impl_->turned_reach);
  }
  b = Eigen::AlignedBox3d(b.min() + at - Eigen::Vector3d::Constant(reach),
                          b.max() + at + Eigen::Vector3d::Constant(reach));
  impl_->setFocus(b);
}

}  // namespace ariadne
