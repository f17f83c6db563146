#include "ariadne/planner/harmonic.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include "elapsed.h"
#include "sparse_ldl.h"
#include "xfloat.h"

namespace ariadne::planner {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

HarmonicMethod parseHarmonicMethod(const std::string& name) {
  if (name == "ldlt") return HarmonicMethod::Ldlt;
  if (name == "ldlt-xfloat") return HarmonicMethod::LdltXFloat;
  if (name == "ldlt-longdouble") return HarmonicMethod::LdltLongDouble;
  if (name == "ldlt-double") return HarmonicMethod::LdltDouble;
  if (name == "gauss-seidel") return HarmonicMethod::GaussSeidel;
  if (name == "sor") return HarmonicMethod::Sor;
  if (name == "log-gauss-seidel") return HarmonicMethod::LogGaussSeidel;
  throw std::invalid_argument("unknown harmonic method '" + name + "'");
}

const char* toString(HarmonicMethod m) noexcept {
  switch (m) {
    case HarmonicMethod::Ldlt: return "ldlt";
    case HarmonicMethod::LdltXFloat: return "ldlt-xfloat";
    case HarmonicMethod::LdltLongDouble: return "ldlt-longdouble";
    case HarmonicMethod::LdltDouble: return "ldlt-double";
    case HarmonicMethod::GaussSeidel: return "gauss-seidel";
    case HarmonicMethod::Sor: return "sor";
    case HarmonicMethod::LogGaussSeidel: return "log-gauss-seidel";
  }
  return "?";
}

struct HarmonicFunction::Impl {
  const Decomposition* dec = nullptr;
  const std::vector<std::uint8_t>* passable = nullptr;
  std::vector<double> diag;              // per leaf: sum of all face conductances + border
  std::vector<std::int32_t> unknown_of;  // leaf -> position in the factor order, -1 if not passable
  std::variant<SparseLdl<XFloat>, SparseLdl<long double>, SparseLdl<double>> ldl;

  // The Laplacian's diagonal: of every cell, or of those `only` marks (0 for the rest).
  void fillDiagonal(const std::vector<std::uint8_t>* only = nullptr) {
    const std::size_t L = dec->leafCount();
    diag.assign(L, 0.0);
    for (std::size_t i = 0; i < L; ++i) {
      if (only && !(*only)[i]) continue;
      double s = dec->borderConductance(static_cast<std::int32_t>(i));
      for (double c : dec->conductances(static_cast<std::int32_t>(i))) s += c;
      diag[i] = s;
    }
  }

  template <class S>
  void factorAs(HarmonicStats& stats) {
    const std::size_t L = dec->leafCount();
    // Fill-reducing order on the pattern of the passable subgraph.
    std::vector<std::int32_t> leafOf;
    std::vector<std::int32_t> local(L, -1);
    for (std::size_t i = 0; i < L; ++i)
      if ((*passable)[i]) {
        local[i] = static_cast<std::int32_t>(leafOf.size());
        leafOf.push_back(static_cast<std::int32_t>(i));
      }
    const int n = static_cast<int>(leafOf.size());
    std::vector<Eigen::Triplet<double, int>> trip;
    for (int k = 0; k < n; ++k) {
      trip.emplace_back(k, k, 1.0);
      for (std::int32_t j : dec->neighbours(leafOf[k]))
        if (local[j] >= 0) trip.emplace_back(local[j], k, 1.0);
    }
    Eigen::SparseMatrix<double, Eigen::ColMajor, int> pattern(n, n);
    pattern.setFromTriplets(trip.begin(), trip.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;
    Eigen::AMDOrdering<int>()(pattern, order);  // order.indices()[new] = old
    std::vector<std::int32_t> newOf(n);
    for (int k = 0; k < n; ++k) newOf[order.indices()[k]] = k;
    unknown_of.assign(L, -1);
    for (int k = 0; k < n; ++k) unknown_of[leafOf[k]] = newOf[k];

    SymmetricCsc<S> A;
    A.n = n;
    A.colptr.assign(n + 1, 0);
    A.diag.resize(n);
    std::vector<std::int32_t> oldOfNew(n);
    for (int k = 0; k < n; ++k) oldOfNew[newOf[k]] = k;
    for (int c = 0; c < n; ++c) {
      const std::int32_t leaf = leafOf[oldOfNew[c]];
      A.diag[c] = S(diag[leaf]);
      auto nb = dec->neighbours(leaf);
      auto cd = dec->conductances(leaf);
      for (std::size_t e = 0; e < nb.size(); ++e) {
        const std::int32_t r = unknown_of[nb[e]];
        if (r >= 0 && r < c) {
          A.rows.push_back(r);
          A.values.push_back(S(-cd[e]));
        }
      }
      A.colptr[c + 1] = static_cast<std::int32_t>(A.rows.size());
    }
    auto& f = ldl.template emplace<SparseLdl<S>>();
    if (!f.factor(A)) throw std::runtime_error("harmonic function: singular cell-graph Laplacian");
    stats.factor_nonzeros = f.nonZeros();
    stats.precision = std::is_same_v<S, XFloat> ? "xfloat" : std::is_same_v<S, double> ? "double" : "long double";
    stats.unknowns = static_cast<std::size_t>(n);
  }

  // Solves with the factor held in scalar F, the right-hand side carried in V.
  template <class F, class V = F>
  void solveAs(std::int32_t goal, std::vector<double>& potential) const {
    using S = V;
    const auto& f = std::get<SparseLdl<F>>(ldl);
    const std::size_t L = dec->leafCount();
    std::vector<S> x(statsN(), S(0.0));
    x[unknown_of[goal]] = S(1.0);
    f.solve(x);
    const double top = logOf(x[unknown_of[goal]]);
    potential.assign(L, kInf);
    for (std::size_t i = 0; i < L; ++i) {
      const std::int32_t k = unknown_of[i];
      if (k < 0) continue;
      const double lg = logOf(x[k]);
      potential[i] = std::isfinite(lg) ? top - lg : kInf;  // zero (not reached, or underflow) -> +inf
    }
    potential[goal] = 0.0;
  }
  std::size_t statsN() const {
    std::size_t n = 0;
    for (std::int32_t k : unknown_of) n += k >= 0;
    return n;
  }

  // The goal's connected component of passable cells, for the iterative methods.
  std::vector<std::int32_t> component(std::int32_t goal) const {
    std::vector<std::uint8_t> seen(dec->leafCount(), 0);
    std::vector<std::int32_t> out{goal};
    seen[goal] = 1;
    for (std::size_t h = 0; h < out.size(); ++h)
      for (std::int32_t j : dec->neighbours(out[h]))
        if ((*passable)[j] && !seen[j]) {
          seen[j] = 1;
          out.push_back(j);
        }
    return out;
  }
};

HarmonicFunction::HarmonicFunction(HarmonicOptions options) : options_(options), impl_(std::make_unique<Impl>()) {}
HarmonicFunction::~HarmonicFunction() = default;
HarmonicFunction::HarmonicFunction(HarmonicFunction&&) noexcept = default;
HarmonicFunction& HarmonicFunction::operator=(HarmonicFunction&&) noexcept = default;

void HarmonicFunction::setup(const Decomposition& dec, const std::vector<std::uint8_t>& passable) {
  const auto t0 = std::chrono::steady_clock::now();
  stats_ = {};
  impl_->dec = &dec;
  impl_->passable = &passable;
  impl_->fillDiagonal();
  switch (options_.method) {
    case HarmonicMethod::Ldlt: impl_->factorAs<double>(stats_); break;
    case HarmonicMethod::LdltXFloat: impl_->factorAs<XFloat>(stats_); break;
    case HarmonicMethod::LdltLongDouble: impl_->factorAs<long double>(stats_); break;
    case HarmonicMethod::LdltDouble: impl_->factorAs<double>(stats_); break;
    default: break;
  }
  stats_.setup_ms = msSince(t0);
}

std::size_t HarmonicFunction::solveHeld(const Decomposition& dec, const std::vector<std::uint8_t>& passable,
                                        const std::vector<std::uint8_t>& unknown, std::vector<double>& potential) {
  const std::size_t L = dec.leafCount();
  Impl im;
  im.dec = &dec;
  im.passable = &unknown;  // the factor's unknowns
  im.fillDiagonal(&unknown);
  HarmonicStats st;
  im.factorAs<double>(st);
  if (st.unknowns == 0) return 0;
  // φ = exp(-U) up to the goal's factor, which the held cells already carry; in XFloat, since
  // U runs to thousands along long corridors.
  std::vector<XFloat> x(st.unknowns, XFloat(0.0));
  for (std::size_t i = 0; i < L; ++i) {
    const std::int32_t k = im.unknown_of[i];
    if (k < 0) continue;
    auto nb = dec.neighbours(static_cast<std::int32_t>(i));
    auto cd = dec.conductances(static_cast<std::int32_t>(i));
    for (std::size_t e = 0; e < nb.size(); ++e) {
      const auto j = static_cast<std::size_t>(nb[e]);
      if (!passable[j] || unknown[j] || !std::isfinite(potential[j])) continue;
      x[std::size_t(k)] += XFloat(cd[e]) * fromLog(-potential[j]);
    }
  }
  std::get<SparseLdl<double>>(im.ldl).solve(x);
  for (std::size_t i = 0; i < L; ++i) {
    const std::int32_t k = im.unknown_of[i];
    if (k < 0) continue;
    const double lg = logOf(x[std::size_t(k)]);
    potential[i] = std::isfinite(lg) ? -lg : kInf;
  }
  return st.unknowns;
}

void HarmonicFunction::solve(std::int32_t goal, std::vector<double>& potential) {
  const auto t0 = std::chrono::steady_clock::now();
  const Decomposition& dec = *impl_->dec;
  const auto& passable = *impl_->passable;
  const std::size_t L = dec.leafCount();
  stats_.iterations = 1;
  stats_.converged = true;
  bool checked = false;
  switch (options_.method) {
    case HarmonicMethod::Ldlt:
      // The factor's entries are conductance-sized; it is φ that spans hundreds of decades, so the
      // substitutions run in XFloat. Should a fill entry have underflowed in double, the check
      // finds the stall and the factorisation is redone in XFloat.
      if (std::holds_alternative<SparseLdl<double>>(impl_->ldl)) {
        impl_->solveAs<double, XFloat>(goal, potential);
        stats_.precision = "double factor, xfloat solve";
        stats_.stalled_cells = stalledCells(dec, passable, potential, goal);
        checked = true;
        if (stats_.stalled_cells == 0) break;
        impl_->factorAs<XFloat>(stats_);
      }
      impl_->solveAs<XFloat>(goal, potential);
      checked = false;
      break;
    case HarmonicMethod::LdltXFloat: impl_->solveAs<XFloat>(goal, potential); break;
    case HarmonicMethod::LdltLongDouble: impl_->solveAs<long double>(goal, potential); break;
    case HarmonicMethod::LdltDouble: impl_->solveAs<double>(goal, potential); break;
    case HarmonicMethod::GaussSeidel:
    case HarmonicMethod::Sor: {
      const double omega = options_.method == HarmonicMethod::Sor ? options_.omega : 1.0;
      const auto cells = impl_->component(goal);
      stats_.unknowns = cells.size();
      std::vector<double> phi(L, 0.0);
      phi[goal] = 1.0;
      stats_.converged = false;
      int sweep = 0;
      while (sweep < options_.max_sweeps) {
        ++sweep;
        double worst = 0;
        for (std::int32_t i : cells) {
          if (i == goal) continue;
          double s = 0;
          auto nb = dec.neighbours(i);
          auto cd = dec.conductances(i);
          for (std::size_t e = 0; e < nb.size(); ++e)
            if (passable[nb[e]]) s += cd[e] * phi[nb[e]];
          const double gs = s / impl_->diag[i];
          const double next = std::max(0.0, phi[i] + omega * (gs - phi[i]));
          if (next > 0) worst = std::max(worst, std::fabs(next - phi[i]) / next);
          phi[i] = next;
        }
        if (worst < options_.tolerance) {
          stats_.converged = true;
          break;
        }
      }
      stats_.iterations = sweep;
      potential.assign(L, kInf);
      for (std::int32_t i : cells) potential[i] = phi[i] > 0 ? -std::log(phi[i]) : kInf;
      break;
    }
    case HarmonicMethod::LogGaussSeidel: {
      const auto cells = impl_->component(goal);
      stats_.unknowns = cells.size();
      std::vector<double> psi(L, -kInf);
      psi[goal] = 0.0;
      std::vector<double> logDiag(L);
      for (std::size_t i = 0; i < L; ++i) logDiag[i] = std::log(impl_->diag[i]);
      stats_.converged = false;
      int sweep = 0;
      while (sweep < options_.max_sweeps) {
        ++sweep;
        double worst = 0;
        for (std::int32_t i : cells) {
          if (i == goal) continue;
          auto nb = dec.neighbours(i);
          auto cd = dec.conductances(i);
          double mx = -kInf;
          for (std::size_t e = 0; e < nb.size(); ++e)
            if (passable[nb[e]]) mx = std::max(mx, std::log(cd[e]) + psi[nb[e]]);
          if (mx == -kInf) continue;
          double s = 0;
          for (std::size_t e = 0; e < nb.size(); ++e)
            if (passable[nb[e]]) s += std::exp(std::log(cd[e]) + psi[nb[e]] - mx);
          const double next = mx + std::log(s) - logDiag[i];
          const double change = psi[i] == -kInf ? kInf : std::fabs(next - psi[i]);
          worst = std::max(worst, change);
          psi[i] = next;
        }
        if (worst < options_.tolerance) {
          stats_.converged = true;
          break;
        }
      }
      stats_.iterations = sweep;
      potential.assign(L, kInf);
      for (std::int32_t i : cells) potential[i] = psi[i] == -kInf ? kInf : -psi[i];
      break;
    }
  }
  if (!checked) stats_.stalled_cells = stalledCells(dec, passable, potential, goal);
  stats_.solve_ms = msSince(t0);
}

std::size_t HarmonicFunction::stalledCells(const Decomposition& dec, const std::vector<std::uint8_t>& passable,
                                           const std::vector<double>& potential, std::int32_t goal) {
  // Walk the goal's component; every member but the goal needs a strictly lower finite neighbour.
  std::vector<std::uint8_t> seen(dec.leafCount(), 0);
  std::vector<std::int32_t> queue{goal};
  seen[goal] = 1;
  std::size_t stalled = 0;
  for (std::size_t h = 0; h < queue.size(); ++h) {
    const std::int32_t i = queue[h];
    bool better = false;
    for (std::int32_t j : dec.neighbours(i)) {
      if (!passable[j]) continue;
      if (potential[j] < potential[i]) better = true;
      if (!seen[j]) {
        seen[j] = 1;
        queue.push_back(j);
      }
    }
    if (i != goal && (!better || !std::isfinite(potential[i]))) ++stalled;
  }
  return stalled;
}

}  // namespace ariadne::planner
