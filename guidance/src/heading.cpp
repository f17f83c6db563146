#include "ariadne/guidance/heading.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ariadne/common/scene.h"

namespace ariadne::guidance {

double unrolledHeading(double theta, double cut) noexcept { return wrapInto(theta, cut, 2 * kPi); }

double unrollCut(const CellModel& model, std::span<const double> headings, std::span<const double> path) {
  if (model.dim != 3 || model.cells.empty()) throw std::invalid_argument("unrollCut: an SE2 model has three axes");
  const double lo = model.lo.z();
  double finest = 2 * kPi;
  for (const Cell& c : model.cells) finest = std::min(finest, c.size.z());
  // Candidate cuts: the finest cells' boundaries, K of them round the turn.
  const int K = std::clamp(int(std::lround(2 * kPi / finest)), 1, 1 << 16);
  const double step = 2 * kPi / K;
  auto index = [&](double theta) { return std::clamp(int(std::lround((theta - lo) / step)), 0, K); };
  std::vector<int> straddled(std::size_t(K) + 1, 0), used(std::size_t(K), 0);
  auto use = [&](int k) { used[std::size_t(((k % K) + K) % K)] = 1; };
  for (const Cell& c : model.cells) {
    const int a = index(c.centre.z() - 0.5 * c.size.z()), b = index(c.centre.z() + 0.5 * c.size.z());
    if (b > a + 1) {  // the boundaries strictly inside it
      ++straddled[std::size_t(a) + 1];
      --straddled[std::size_t(b)];
    }
    if (c.cls == CellClass::Channel)
      for (int k = a; k <= b; ++k) use(k);
  }
  auto useHeading = [&](double theta) {
    const double x = (unrolledHeading(theta, lo) - lo) / step;
    use(int(std::floor(x)));
    use(int(std::ceil(x)));
  };
  for (double h : headings) useHeading(h);
  for (std::size_t i = 0; i < path.size(); ++i) {
    useHeading(path[i]);
    if (i == 0) continue;
    const double turn = wrapAngle(path[i] - path[i - 1]);
    const int n = int(std::ceil(std::fabs(turn) / step)) + 1;
    for (int k = 1; k < n; ++k) useHeading(path[i - 1] + turn * k / n);
  }
  // Steps round the turn from each candidate to the nearest used one: two sweeps each way.
  std::vector<int> dist(std::size_t(K), 1 << 30);
  for (int pass = 0; pass < 2; ++pass)
    for (int k = 0; k < 2 * K; ++k) {
      const int i = pass == 0 ? k % K : (2 * K - 1 - k) % K, prev = pass == 0 ? (i + K - 1) % K : (i + 1) % K;
      if (used[std::size_t(i)]) dist[std::size_t(i)] = 0;
      else dist[std::size_t(i)] = std::min(dist[std::size_t(i)], dist[std::size_t(prev)] + 1);
    }
  int best = -1, run = 0;
  for (int k = 0; k < K; ++k) {
    run += straddled[std::size_t(k)];
    if (run > 0 || dist[std::size_t(k)] == 0) continue;
    if (best < 0 || dist[std::size_t(k)] > dist[std::size_t(best)]) best = k;
  }
  if (best < 0)
    throw std::runtime_error(
        "the channel (or the path) takes every heading once round: SE2 guidance unrolls the "
        "turn where the guidance never goes, and there is no such heading");
  return lo + best * step;
}

Cell headingInArc(Cell c, double radius, double cut) noexcept {
  c.centre.z() = unrolledHeading(c.centre.z(), cut) * radius;
  c.size.z() *= radius;
  return c;
}

Vec3 headingInArc(Vec3 q, double radius, double cut) noexcept {
  q.z() = unrolledHeading(q.z(), cut) * radius;
  return q;
}

WorkspaceMapping turningMapping(const Scene& scene, const DeviceCapabilities& caps, double force_scale) {
  WorkspaceMapping m = WorkspaceMapping::fit(scene.lo, scene.hi, 2, caps, force_scale);
  m.dim = 3;
  m.offset.z() = robotSwing(scene) * scene.init.z();
  return m;
}

double turningLever(const Scene& scene, const WorkspaceMapping& mapping) noexcept {
  return robotSwing(scene) / mapping.scale;
}

Vec3 headingInto(Vec3 q, double lo, double period) noexcept {
  if (period > 0) q.z() = wrapInto(q.z(), lo, period);
  return q;
}

Vec3 headingInRadians(Vec3 q, double radius) noexcept {
  q.z() = wrapAngle(q.z() / radius);
  return q;
}

CellModel headingInArc(const CellModel& model, double radius, double cut) {
  if (model.dim != 3) throw std::invalid_argument("headingInArc: an SE2 model has three axes");
  if (!(radius > 0) || !std::isfinite(radius)) throw std::invalid_argument("headingInArc: the radius must be > 0");
  CellModel m;
  m.dim = 3;
  m.lo = model.lo;
  m.hi = model.hi;
  m.lo.z() = cut * radius;
  m.hi.z() = (cut + 2 * kPi) * radius;
  m.cells.reserve(model.cells.size());
  for (const Cell& c : model.cells) m.cells.push_back(headingInArc(c, radius, cut));
  m.adj.reserve(model.adj.size());
  for (std::int32_t i = 0; i < std::int32_t(m.cells.size()); ++i) {
    const Cell& a = m.cells[std::size_t(i)];
    for (std::int32_t j : model.neighbours(i)) {
      const Cell& b = m.cells[std::size_t(j)];
      // Neighbours across the cut lie a turn apart now.
      if (std::fabs(a.centre.z() - b.centre.z()) <= 0.5 * (a.size.z() + b.size.z()) * (1 + 1e-9)) m.adj.push_back(j);
    }
    m.adj_offset.push_back(std::int32_t(m.adj.size()));
  }
  m.goal_cell = model.goal_cell;
  m.goal = headingInArc(model.goal, radius, cut);
  return m;
}

}  // namespace ariadne::guidance
