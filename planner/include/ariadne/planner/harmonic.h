#pragma once
// The harmonic function on the cell graph (Kautham planner, section II).
//
// Free cells (transparency >= Δ_obstacle) are the unknowns; C_O cells and the C-space border are
// held at 0 and the goal is the source: the solution is G(·, goal), the goal's column of the
// inverse of the cell-graph Laplacian, which equals the hitting-probability form (goal 1,
// obstacles and border 0) up to one factor. Neighbour weights are face area over centre distance,
// so cells of any size meet consistently. The potential is U = ln φ(goal) − ln φ: U_L = 0 at the
// goal, rising away from it, +inf where the goal cannot be reached.
//
// Default method ("ldlt"): sparse LDL^T with a fill-reducing (AMD) order. Along long corridors φ
// leaves double's range (and long double's, for long enough ones), where iterative methods and
// double solves stall (docs/planner.md). The factor's entries stay conductance-sized, so it is
// computed in double, and the substitutions run in XFloat, a double mantissa with an unbounded
// exponent. The no-stall property is checked after the solve; should it fail (a fill entry lost to
// underflow), the factorisation is redone in XFloat. The factor depends on the cells only, so a
// goal move costs one forward and back substitution.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ariadne/planner/decomposition.h"

namespace ariadne::planner {

enum class HarmonicMethod {
  Ldlt,            // default: double factor, XFloat substitutions, checked
  LdltXFloat,      // XFloat throughout
  LdltLongDouble,  // same factorisation in 80-bit long double (range to about 1e-4951)
  LdltDouble,      // same in double: underflows on long mazes
  GaussSeidel,     // φ form, ω = 1
  Sor,             // φ form, over-relaxed as in the paper
  LogGaussSeidel,  // Gauss–Seidel on ln φ with log-sum-exp updates
};
HarmonicMethod parseHarmonicMethod(const std::string& name);  // throws std::invalid_argument
const char* toString(HarmonicMethod m) noexcept;

struct HarmonicOptions {
  HarmonicMethod method = HarmonicMethod::Ldlt;
  double omega = 1.5;        // SOR relaxation
  int max_sweeps = 20000;    // iterative methods
  double tolerance = 1e-10;  // iterative methods: largest relative change in a sweep
};

struct HarmonicStats {
  std::size_t unknowns = 0;  // cells solved for
  int iterations = 0;        // sweeps (iterative) or 1 (direct)
  bool converged = true;
  std::size_t factor_nonzeros = 0;  // direct methods
  const char* precision = "";       // direct methods: the scalar of the factor in use
  std::size_t stalled_cells = 0;    // of the last solve (see stalledCells), checked once per solve
  double setup_ms = 0, solve_ms = 0;
};

class HarmonicFunction {
 public:
  explicit HarmonicFunction(HarmonicOptions options = {});
  ~HarmonicFunction();
  HarmonicFunction(HarmonicFunction&&) noexcept;
  HarmonicFunction& operator=(HarmonicFunction&&) noexcept;

  // Builds the system over the passable leaves and, for direct methods, factorises it.
  void setup(const Decomposition& dec, const std::vector<std::uint8_t>& passable);
  // Fills potential[leaf] for a goal leaf (which must be passable).
  void solve(std::int32_t goal, std::vector<double>& potential);
  const HarmonicStats& stats() const noexcept { return stats_; }
  const HarmonicOptions& options() const noexcept { return options_; }

  // The harmonic function on the `unknown` cells alone, every other passable cell held at its
  // potential (C_O and the border at 0, as in a whole solve); fills `potential` for the unknown
  // cells (+inf where no held cell is reached) and returns how many there were.
  static std::size_t solveHeld(const Decomposition& dec, const std::vector<std::uint8_t>& passable,
                               const std::vector<std::uint8_t>& unknown, std::vector<double>& potential);
  // Passable cells connected to the goal that have no neighbour of strictly lower potential, or an
  // infinite one: each is a place where steepest descent would stall. Must be zero.
  static std::size_t stalledCells(const Decomposition& dec, const std::vector<std::uint8_t>& passable,
                                  const std::vector<double>& potential, std::int32_t goal);

 private:
  struct Impl;
  HarmonicOptions options_;
  HarmonicStats stats_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ariadne::planner
