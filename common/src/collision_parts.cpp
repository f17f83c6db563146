#include "collision_parts.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

#include "ariadne/common/error.h"
#include "gjk.h"

namespace ariadne {

// FCL's own GJK (not libccd, which allocates on every call), into a result whose contact list
// keeps its capacity: a boolean query allocates nothing, so the 1 kHz loop may ask it.
bool pairCollides(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, fcl::CollisionResultd& res) {
  static const fcl::CollisionRequestd req = [] {
    fcl::CollisionRequestd r;
    r.gjk_solver_type = fcl::GST_INDEP;
    return r;
  }();
  res.clear();
  return fcl::collide(a, b, req, res) > 0;
}

namespace {

// A placed primitive's world bounding box (exact for spheres, boxes and cylinders).
Eigen::AlignedBox3d solidBox(const primitive::Solid& s) {
  const Eigen::Vector3d c = s.pose.translation();
  Eigen::Vector3d e = Eigen::Vector3d::Constant(s.r);
  if (s.kind == primitive::Kind::Box) e = s.pose.linear().cwiseAbs() * s.half;
  if (s.kind == primitive::Kind::Cylinder) {
    const Eigen::Vector3d axis = s.pose.linear().col(2);
    for (int i = 0; i < 3; ++i)
      e[i] = s.half_length * std::fabs(axis[i]) + s.r * std::sqrt(std::max(0.0, 1 - axis[i] * axis[i]));
  }
  return Eigen::AlignedBox3d(c - e, c + e);
}

}  // namespace

primitive::Solid solidOf(const Shape& s, const Eigen::Isometry3d& pose, double grow, double grow_z) {
  primitive::Solid p;
  p.setPose(pose);
  switch (s.kind) {
    case Shape::Kind::Box:
      p.kind = primitive::Kind::Box;
      p.half = Eigen::Vector3d(s.size.x() / 2 + grow, s.size.y() / 2 + grow, s.size.z() / 2 + grow_z);
      break;
    case Shape::Kind::Sphere:
      p.kind = primitive::Kind::Sphere;
      p.r = s.radius + grow;
      break;
    case Shape::Kind::Cylinder:
      p.kind = primitive::Kind::Cylinder;
      p.r = s.radius + grow;
      p.half_length = s.length / 2 + grow_z;
      break;
    case Shape::Kind::Mesh: break;
  }
  return p;
}

namespace {

double signedVolume(const Mesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += m.vertices[std::size_t(t[0])].dot(m.vertices[std::size_t(t[1])].cross(m.vertices[std::size_t(t[2])]));
  return v / 6;
}

// A cavity's shell (its triangles facing inwards: negative volume) inside another piece bounds one
// solid with it, the hollow between: merged back into that piece, so that parity counts both.
void mergeCavities(std::vector<Mesh>& pieces) {
  const std::size_t n = pieces.size();
  std::vector<double> vol(n);
  std::vector<Eigen::AlignedBox3d> box(n);
  for (std::size_t i = 0; i < n; ++i) {
    vol[i] = signedVolume(pieces[i]);
    for (const auto& v : pieces[i].vertices) box[i].extend(v);
  }
  std::vector<std::unique_ptr<TriangleTree>> tree(n);
  std::vector<bool> gone(n, false);
  for (std::size_t j = 0; j < n; ++j) {
    if (!(vol[j] < 0)) continue;
    for (std::size_t i = 0; i < n; ++i) {
      if (i == j || gone[i] || !(vol[i] > 0) || !box[i].contains(box[j])) continue;
      if (!tree[i]) {
        tree[i] = std::make_unique<TriangleTree>();
        tree[i]->build(pieces[i].vertices, pieces[i].triangles, Eigen::Isometry3d::Identity());
      }
      if (!tree[i]->contains(pieces[j].vertices.front())) continue;
      Mesh& into = pieces[i];
      const int o = static_cast<int>(into.vertices.size());
      into.vertices.insert(into.vertices.end(), pieces[j].vertices.begin(), pieces[j].vertices.end());
      for (const auto& t : pieces[j].triangles) into.triangles.push_back({t[0] + o, t[1] + o, t[2] + o});
      gone[j] = true;
      break;
    }
  }
  std::vector<Mesh> kept;
  for (std::size_t i = 0; i < n; ++i)
    if (!gone[i]) kept.push_back(std::move(pieces[i]));
  pieces = std::move(kept);
}

}  // namespace

std::vector<Mesh> meshPieces(const Mesh& m, std::size_t max_pieces) {
  const std::size_t n = m.vertices.size();
  std::map<std::array<double, 3>, std::size_t> ids;
  std::vector<std::size_t> parent(n);
  for (std::size_t k = 0; k < n; ++k)
    parent[k] =
        ids.emplace(std::array<double, 3>{m.vertices[k].x(), m.vertices[k].y(), m.vertices[k].z()}, k).first->second;
  const auto root = [&](std::size_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  for (const auto& t : m.triangles) {
    if (std::any_of(t.begin(), t.end(), [&](int k) { return k < 0 || std::size_t(k) >= n; })) return {};
    for (int e = 1; e < 3; ++e) {
      const std::size_t a = root(std::size_t(t[0])), b = root(std::size_t(t[std::size_t(e)]));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::map<std::size_t, std::size_t> piece;  // root -> index, in the order triangles meet them
  for (const auto& t : m.triangles) piece.emplace(root(std::size_t(t[0])), piece.size());
  if (piece.size() < 2 || piece.size() > max_pieces) return {};
  std::vector<Mesh> out(piece.size());
  std::vector<int> local(n, -1);
  for (const auto& t : m.triangles) {
    Mesh& p = out[piece.at(root(std::size_t(t[0])))];
    std::array<int, 3> u{};
    for (int e = 0; e < 3; ++e) {
      int& l = local[std::size_t(t[std::size_t(e)])];
      if (l < 0) {
        l = static_cast<int>(p.vertices.size());
        p.vertices.push_back(m.vertices[std::size_t(t[std::size_t(e)])]);
      }
      u[std::size_t(e)] = l;
    }
    p.triangles.push_back(u);
  }
  mergeCavities(out);
  if (out.size() < 2) return {};
  return out;
}

std::shared_ptr<fcl::CollisionGeometryd> makeGeometry(const Shape& s) {
  switch (s.kind) {
    case Shape::Kind::Box: return std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    case Shape::Kind::Sphere: return std::make_shared<fcl::Sphered>(s.radius);
    case Shape::Kind::Cylinder: return std::make_shared<fcl::Cylinderd>(s.radius, s.length);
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

double boxDistance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  return (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(0.0).norm();
}

double pairDistance(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b) {
  fcl::DistanceRequestd req;
  fcl::DistanceResultd res;
  fcl::distance(a, b, req, res);
  return res.min_distance;  // 0 or negative when they overlap, depending on the pair
}

bool pairNearest(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, double& distance, Eigen::Vector3d& on_a,
                 Eigen::Vector3d& on_b) {
  fcl::DistanceRequestd req;
  req.enable_nearest_points = true;
  fcl::DistanceResultd res;
  fcl::distance(a, b, req, res);
  distance = res.min_distance;
  on_a = res.nearest_points[0];
  on_b = res.nearest_points[1];
  return distance > 0;
}

// Robot part a against obstacle part b: a closed form where the pair has one
// (primitive_tests.h), GJK for any other pair of primitives and for a primitive against a mesh's
// triangles (gjk.h), FCL's narrow phase only for a mesh robot. FCL allocates on every call; the
// others never do, so the 1 kHz loop may ask about any scene whose robot is made of primitives.
namespace {
bool surfacesMeet(CollisionPart& a, CollisionPart& b, fcl::CollisionResultd& res) {
  bool handled = false;
  const bool hit = primitive::overlap(a.solid, b.solid, handled);
  if (handled) return hit;
  if (a.solid.kind != primitive::Kind::None) {
    gjk::Convex ca;
    ca.solid = &a.solid;
    if (b.solid.kind != primitive::Kind::None) {
      gjk::Convex cb;
      cb.solid = &b.solid;
      return gjk::overlap(ca, cb);
    }
    if (b.mesh && a.solid.kind == primitive::Kind::Sphere) {
      const Eigen::Vector3d c = a.solid.pose.translation();
      const double r2 = a.solid.r * a.solid.r;
      return b.mesh->any(solidBox(a.solid),
                         [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
                           return primitive::pointTriangleDistance2(c, p, q, r) <= r2;
                         });
    }
    if (b.mesh) {
      return b.mesh->any(solidBox(a.solid),
                         [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
                           gjk::Convex t;
                           t.tri[0] = p;
                           t.tri[1] = q;
                           t.tri[2] = r;
                           return gjk::overlap(ca, t);
                         });
    }
  }
  return pairCollides(a.fcl(), b.fcl(), res);
}
}  // namespace

// Surfaces first; where none meet, a part wholly inside a closed mesh obstacle (a thick wall
// read from a model file) still collides.
bool partsCollide(CollisionPart& a, CollisionPart& b, fcl::CollisionResultd& res) {
  if (surfacesMeet(a, b, res)) return true;
  if (!b.mesh || !b.mesh->closed()) return false;
  // Wholly inside means inside the mesh's box first: that rules out a plate thinner than the part.
  const Eigen::Vector3d p = a.solid.pose * a.anchor;
  if (!b.box.contains(a.solid.kind == primitive::Kind::None ? Eigen::AlignedBox3d(p, p) : solidBox(a.solid)))
    return false;
  return b.mesh->contains(p);
}

Eigen::AlignedBox3d alignedBox(const primitive::Solid& b) {
  const Eigen::Vector3d c = b.pose.translation();
  return Eigen::AlignedBox3d(c - b.half, c + b.half);
}

double deepestContact(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, size_t contacts) {
  fcl::CollisionRequestd req(contacts, true);
  fcl::CollisionResultd res;
  fcl::collide(a, b, req, res);
  double deepest = 0;
  for (size_t i = 0; i < res.numContacts(); ++i) deepest = std::max(deepest, res.getContact(i).penetration_depth);
  return std::isfinite(deepest) ? deepest : 0.0;
}

}  // namespace ariadne
