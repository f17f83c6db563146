// Fuzz target: Kautham problem files (docs/scenes.md). The input is the text of a <Problem>; it is
// named as if it lay in tests/data/kautham/problems/R2, so that the models and controls it names
// resolve to the test data (read only). ariadne::InputError is the one expected error; a problem
// that loads must be a scene the planner can take.
#include <cmath>
#include <cstdint>
#include <string>

#include "ariadne/common/error.h"
#include "ariadne/kautham/problem.h"
#include "fuzz_check.h"

using namespace ariadne;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scene s;
  try {
    s = kautham::parseProblem(text, ARIADNE_SOURCE_DIR "/tests/data/kautham/problems/R2/fuzz.xml",
                              {ARIADNE_SOURCE_DIR "/tests/data/kautham/extra"});
  } catch (const InputError& e) {
    FUZZ_CHECK(!e.message().empty());
    return 0;
  }
  FUZZ_CHECK(s.dim == 2 || s.dim == 3);
  for (int a = 0; a < s.dim; ++a) FUZZ_CHECK(std::isfinite(s.lo[a]) && std::isfinite(s.hi[a]) && s.lo[a] < s.hi[a]);
  if (s.dim == 2) FUZZ_CHECK(s.lo.z() == s.hi.z() && s.init.z() == s.lo.z() && s.goal.z() == s.lo.z());
  FUZZ_CHECK(s.inBounds(s.init) && s.inBounds(s.goal));
  FUZZ_CHECK(s.init.allFinite() && s.goal.allFinite());
  FUZZ_CHECK(!s.robot.shapes.empty());
  for (const Body* b : {&s.robot}) FUZZ_CHECK(b->pose.matrix().allFinite());
  for (const Body& b : s.obstacles) {
    FUZZ_CHECK(b.pose.matrix().allFinite());
    for (const Shape& sh : b.shapes) {
      FUZZ_CHECK(sh.pose.matrix().allFinite());
      for (const auto& v : sh.mesh.vertices) FUZZ_CHECK(v.allFinite());
    }
  }
  return 0;
}
