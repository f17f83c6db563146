// A URDF file as one rigid body: its links' collision geometry (visual where a link has none),
// placed by the fixed joints between them. urdfdom parses; Kautham's models are single links.
#include "urdf_body.h"

#include <filesystem>
#include <functional>
#include <urdf_parser/urdf_parser.h>

#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"
#include "ariadne/kautham/problem.h"

namespace ariadne::kautham {
namespace {

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return t;
}

Shape shapeOf(const urdf::Geometry& g, const std::filesystem::path& dir, const std::string& file,
              const std::string& link) {
  Shape s;
  const std::string where = "<link name=\"" + link + "\">: ";
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      s.kind = Shape::Kind::Box;
      s.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      if (!s.size.allFinite() || (s.size.array() <= 0).any())
        throw InputError(file, 0, where + "<box> size must be > 0");
      break;
    }
    case urdf::Geometry::SPHERE:
      s.kind = Shape::Kind::Sphere;
      s.radius = static_cast<const urdf::Sphere&>(g).radius;
      if (!(s.radius > 0)) throw InputError(file, 0, where + "<sphere> radius must be > 0");
      break;
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      s.kind = Shape::Kind::Cylinder;
      s.radius = c.radius;
      s.length = c.length;
      if (!(s.radius > 0) || !(s.length > 0))
        throw InputError(file, 0, where + "<cylinder> radius and length must be > 0");
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(g);
      if (m.filename.rfind("package://", 0) == 0 || m.filename.rfind("file://", 0) == 0)
        throw InputError(file, 0,
                         where + "<mesh filename=\"" + m.filename +
                             "\">: URIs are not resolved; give a path relative to the URDF file");
      std::filesystem::path model = m.filename;
      if (model.is_relative()) model = dir / model;
      s.kind = Shape::Kind::Mesh;
      s.source = model.string();
      try {
        s.mesh = loadModelMesh(s.source, Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z));
      } catch (const InputError& e) {
        throw InputError(file, 0, where + "<mesh filename=\"" + m.filename + "\">: " + e.what());
      }
      break;
    }
    default: throw InputError(file, 0, where + "a geometry of unknown type");
  }
  return s;
}

}  // namespace

Body loadUrdfBody(const std::string& file, bool isRobot) {
  const std::string xml = readInputFile(file, kMaxSceneBytes, "URDF");
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw InputError(file, 0, "not a URDF robot description urdfdom can read (its message is above)");
  const urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) throw InputError(file, 0, "the URDF has no root link");
  const std::filesystem::path dir = std::filesystem::path(file).parent_path();
  Body body;
  body.name = model->getName();
  std::function<void(const urdf::Link&, const Eigen::Isometry3d&)> walk = [&](const urdf::Link& link,
                                                                              const Eigen::Isometry3d& at) {
    auto add = [&](const auto& parts) {  // collision or visual elements: both have geometry and origin
      for (const auto& part : parts) {
        if (!part || !part->geometry) continue;
        Shape s = shapeOf(*part->geometry, dir, file, link.name);
        s.pose = at * toIsometry(part->origin);
        body.shapes.push_back(std::move(s));
      }
    };
    if (!link.collision_array.empty()) add(link.collision_array);
    else add(link.visual_array);
    for (const auto& j : link.child_joints) {
      if (j->type != urdf::Joint::FIXED)
        throw InputError(file, 0,
                         "<joint name=\"" + j->name + "\">: " + (isRobot ? "robots with joints" : "moving parts") +
                             " are not supported (only translation-only free-flying robots; fixed joints are)");
      const auto child = model->getLink(j->child_link_name);
      if (child) walk(*child, at * toIsometry(j->parent_to_joint_origin_transform));
    }
  };
  walk(*root, Eigen::Isometry3d::Identity());
  if (body.shapes.empty()) throw InputError(file, 0, "no link has collision or visual geometry");
  return body;
}

}  // namespace ariadne::kautham
