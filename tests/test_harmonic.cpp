#include <gtest/gtest.h>

#include <cmath>

#include "ariadne/planner/planner.h"
#include "test_support.h"

using ariadne::planner::HarmonicFunction;
using ariadne::planner::HarmonicMethod;
using ariadne::planner::KauthamPlanner;
using ariadne::planner::PlanStatus;

namespace {

ariadne::Scene smallScene(const std::string& method) {
  return ariadne::parseScene(
      "<scene name='h' dim='2'><bounds min='0 0' max='1 1' z='0'/>"
      "<robot name='r'><sphere radius='0.03'/></robot>"
      "<obstacle name='a'><box size='0.6 0.08 0.2' xyz='0.4 0.5 0'/></obstacle>"
      "<query init='0.2 0.2' goal='0.2 0.8'/><planner max-depth='5' hf-method='" +
          method + "'/></scene>",
      "h.xml");
}

}  // namespace

TEST(Harmonic, EveryMethodAgreesOnASmallScene) {
  KauthamPlanner ref(smallScene("ldlt-xfloat"));
  ASSERT_EQ(ref.solve(), PlanStatus::Solved);
  for (const char* m : {"ldlt", "ldlt-longdouble", "ldlt-double", "gauss-seidel", "sor", "log-gauss-seidel"}) {
    KauthamPlanner p(smallScene(m));
    ASSERT_EQ(p.solve(), PlanStatus::Solved) << m;
    ASSERT_EQ(p.potentials().size(), ref.potentials().size());
    for (std::size_t i = 0; i < ref.potentials().size(); ++i) {
      const double a = ref.potentials()[i], b = p.potentials()[i];
      if (std::isinf(a)) EXPECT_TRUE(std::isinf(b)) << m << " cell " << i;
      else EXPECT_NEAR(a, b, 1e-6 * (1 + a)) << m << " cell " << i;
    }
    EXPECT_EQ(p.channel(), ref.channel()) << m;
  }
}

TEST(Harmonic, PotentialIsHarmonicAtEveryFreeCell) {
  KauthamPlanner p(smallScene("ldlt-xfloat"));
  ASSERT_EQ(p.solve(), PlanStatus::Solved);
  const auto& dec = p.decomposition();
  const auto& U = p.potentials();
  std::size_t checked = 0;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(dec.leafCount()); ++i) {
    if (!p.passable(i) || i == p.goalCell() || std::isinf(U[i])) continue;
    // φ_i · (Σ c_ij + border) = Σ_{free j} c_ij φ_j, with φ = exp(U_i − U) scaled to cell i.
    double lhs = dec.borderConductance(i), rhs = 0;
    auto nb = dec.neighbours(i);
    auto cd = dec.conductances(i);
    for (std::size_t e = 0; e < nb.size(); ++e) {
      lhs += cd[e];
      if (p.passable(nb[e]) && std::isfinite(U[nb[e]])) rhs += cd[e] * std::exp(U[i] - U[nb[e]]);
    }
    EXPECT_NEAR(rhs / lhs, 1.0, 1e-9) << "cell " << i;
    ++checked;
  }
  EXPECT_GT(checked, 50u);
}

// The known trap: along a long corridor of small cells φ falls below double's range.
TEST(Harmonic, NoStallOnALongSerpentineCorridor) {
  const auto scene = ariadne::parseScene(ariadne::test::serpentineScene(19, 9), "serpentine.xml");
  KauthamPlanner p(scene);
  ASSERT_EQ(p.solve(), PlanStatus::Solved) << p.message();
  EXPECT_EQ(p.stats().stalled_cells, 0u);
  EXPECT_STREQ(p.harmonicStats().precision, "double factor, xfloat solve");
  const double Uinit = p.potentials()[p.initCell()];
  EXPECT_GT(Uinit, 745.0) << "the corridor should be long enough that exp(-U) underflows double";
  // Independent check of the property on the whole component.
  EXPECT_EQ(HarmonicFunction::stalledCells(
                p.decomposition(),
                [&] {
                  std::vector<std::uint8_t> v(p.decomposition().leafCount());
                  for (std::size_t i = 0; i < v.size(); ++i) v[i] = p.passable(i);
                  return v;
                }(),
                p.potentials(), p.goalCell()),
            0u);
  // From every free cell connected to the goal, steepest descent reaches the goal.
  std::size_t reached = 0;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(p.decomposition().leafCount()); i += 37)
    if (p.passable(i) && std::isfinite(p.potentials()[i])) {
      auto ch = p.localChannel(i);
      ASSERT_FALSE(ch.empty()) << "descent stalled from cell " << i;
      EXPECT_EQ(ch.back(), p.goalCell());
      ++reached;
    }
  EXPECT_GT(reached, 100u);
}

TEST(Harmonic, DoubleFactorisationStallsWhereXFloatDoesNot) {
  auto scene = ariadne::parseScene(ariadne::test::serpentineScene(19, 9), "serpentine.xml");
  scene.planner.hf_method = "ldlt-double";
  KauthamPlanner p(scene);
  p.solve();
  EXPECT_GT(p.stats().stalled_cells, 100u) << "the trap this planner avoids should be visible in double";
}
