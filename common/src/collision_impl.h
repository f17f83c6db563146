#pragma once
// CollisionChecker's state, shared by its queries (collision.cpp) and its bookkeeping of boxes,
// poses and the focus (collision_boxes.cpp). Private to common/.
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "ariadne/common/collision.h"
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
  bool turns = false;   // SE2: q.z() / heading_scale is the heading
  double heading_scale = 1;
  // SE3: the slice's orientation, which turns every query, the identity included (a translation's
  // moveTo() would keep the turn the parts were last given).
  Eigen::Matrix3d slice = Eigen::Matrix3d::Identity();
  bool sliced = false;
  double plane_z = 0;
  double swing = 0;         // SE2: robotSwing()
  double turned_reach = 0;  // SE2: no robot part's box, turned, reaches farther in x,y than this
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
    if (!at.turned) {
      for (auto& p : parts) {
        if (!p.object) continue;
        p.solid.moveTo(p.local.translation() + at.t);
        p.fcl_placed = false;
      }
      return;
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = at.R;
    T.translation() = at.t;
    for (auto& p : parts) {
      if (!p.object) continue;
      p.solid.setPose(T * p.local);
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

}  // namespace ariadne
