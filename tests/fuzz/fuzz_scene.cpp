// Fuzz target: the scene XML loader (docs/scenes.md). The input is the text of a scene file; it is
// named as if it lay in configs/scenes, so that a mesh it names (hole3d's plate_with_hole.stl)
// resolves to the shipped one. ariadne::InputError is the one expected error; a scene that loads
// must satisfy what the loader promises.
#include <cmath>
#include <cstdint>
#include <string>

#include "ariadne/common/error.h"
#include "ariadne/common/scene.h"
#include "fuzz_check.h"

using namespace ariadne;

namespace {

void checkBody(const Body& b, bool robot) {
  FUZZ_CHECK(!b.shapes.empty());
  if (robot) FUZZ_CHECK(b.pose.isApprox(Eigen::Isometry3d::Identity()));
  FUZZ_CHECK(b.pose.matrix().allFinite());
  for (const Shape& s : b.shapes) {
    FUZZ_CHECK(s.pose.matrix().allFinite());
    switch (s.kind) {
      case Shape::Kind::Box: FUZZ_CHECK((s.size.array() > 0).all() && s.size.allFinite()); break;
      case Shape::Kind::Sphere: FUZZ_CHECK(s.radius > 0 && std::isfinite(s.radius)); break;
      case Shape::Kind::Cylinder:
        FUZZ_CHECK(s.radius > 0 && std::isfinite(s.radius) && s.length > 0 && std::isfinite(s.length));
        break;
      case Shape::Kind::Mesh:
        FUZZ_CHECK(!s.mesh.triangles.empty());
        for (const auto& v : s.mesh.vertices) FUZZ_CHECK(v.allFinite());
        for (const auto& t : s.mesh.triangles)
          for (int i : t) FUZZ_CHECK(i >= 0 && std::size_t(i) < s.mesh.vertices.size());
        break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scene s;
  try {
    s = parseScene(text, ARIADNE_SCENE_DIR "/fuzz.xml");
  } catch (const InputError& e) {
    FUZZ_CHECK(!e.message().empty());
    return 0;
  }
  FUZZ_CHECK(s.dim == 2 || s.dim == 3);
  FUZZ_CHECK(!s.name.empty());
  for (int a = 0; a < s.dim; ++a) FUZZ_CHECK(std::isfinite(s.lo[a]) && std::isfinite(s.hi[a]) && s.lo[a] < s.hi[a]);
  if (s.dim == 2) FUZZ_CHECK(s.lo.z() == s.hi.z() && s.init.z() == s.lo.z() && s.goal.z() == s.lo.z());
  if (s.topology() == Space::SE2) {  // the heading: the whole turn, init and goal wrapped into it
    FUZZ_CHECK(s.dim == 3 && s.planar() && std::isfinite(s.height));
    for (const double t : {s.init.z(), s.goal.z()}) FUZZ_CHECK(t >= s.lo.z() && t < s.hi.z());
    FUZZ_CHECK(std::isfinite(robotSwing(s)) && robotSwing(s) >= 0);
  }
  if (s.topology() == Space::SE3)
    FUZZ_CHECK(s.dim == 3 && !s.planar() && s.init_rpy.allFinite() && s.goal_rpy.allFinite());
  FUZZ_CHECK(s.inBounds(s.init) && s.inBounds(s.goal));
  checkBody(s.robot, true);
  for (const Body& b : s.obstacles) checkBody(b, false);
  const PlannerParams& p = s.planner;
  FUZZ_CHECK(p.max_depth >= 1 && p.max_depth <= maxSupportedDepth(s.dim));
  FUZZ_CHECK(p.min_depth >= 0 && p.min_depth <= p.max_depth);
  FUZZ_CHECK(p.obstacle_depth == -1 || (p.obstacle_depth >= 1 && p.obstacle_depth <= p.max_depth));
  FUZZ_CHECK(p.samples_per_cell >= 0 && p.samples_per_cell <= 4096);
  FUZZ_CHECK(p.delta_obstacle >= 0 && p.delta_obstacle <= p.delta_acceptance && p.delta_acceptance <= 1);
  FUZZ_CHECK(p.max_cells >= 1 && p.max_cells <= 1'000'000'000);
  return 0;
}
