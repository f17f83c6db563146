#include "ariadne/guidance/mapping.h"

#include <cmath>
#include <stdexcept>

namespace ariadne::guidance {

WorkspaceMapping WorkspaceMapping::fit(const Vec3& lo, const Vec3& hi, int dim, const DeviceCapabilities& caps,
                                       double force_scale) {
  if (dim != 2 && dim != 3) throw std::invalid_argument("workspace mapping: dim must be 2 or 3");
  if (!(force_scale > 0) || !std::isfinite(force_scale))
    throw std::invalid_argument("workspace mapping: force scale must be > 0");
  WorkspaceMapping m;
  m.dim = dim;
  m.force_scale = force_scale;
  double scale = 0;
  for (int a = 0; a < dim; ++a) {
    const double scene = hi[a] - lo[a], device = caps.workspace_hi[a] - caps.workspace_lo[a];
    if (!(scene > 0) || !(device > 0) || !std::isfinite(scene) || !std::isfinite(device))
      throw std::invalid_argument("workspace mapping: scene bounds and device workspace must be non-empty boxes");
    scale = std::max(scale, scene / device);
  }
  m.scale = scale;
  const Vec3 sceneCentre = (lo + hi) / 2, deviceCentre = (caps.workspace_lo + caps.workspace_hi) / 2;
  m.offset = sceneCentre - scale * deviceCentre;
  if (dim == 2) {
    m.offset.z() = 0;
    m.height = lo.z();
  }
  return m;
}

Vec3 WorkspaceMapping::toScene(const Vec3& p) const noexcept {
  Vec3 q = offset + scale * p;
  if (dim == 2) q.z() = height;
  return q;
}
Vec3 WorkspaceMapping::velocityToScene(const Vec3& v) const noexcept {
  Vec3 w = scale * v;
  if (dim == 2) w.z() = 0;
  return w;
}
Vec3 WorkspaceMapping::toDevice(const Vec3& q) const noexcept {
  Vec3 p = (q - offset) / scale;
  if (dim == 2) p.z() = 0;
  return p;
}
Vec3 WorkspaceMapping::forceToDevice(const Vec3& f) const noexcept {
  Vec3 d = force_scale * f;
  if (dim == 2) d.z() = 0;
  return d;
}

ForceParts WorkspaceMapping::forceToDevice(const ForceParts& p) const noexcept {
  ForceParts d;
  d.goal = forceToDevice(p.goal);
  d.channel = forceToDevice(p.channel);
  d.repulsion = forceToDevice(p.repulsion);
  d.damping = forceToDevice(p.damping);
  d.wall = forceToDevice(p.wall);
  return d;
}

namespace {
GuidanceGains scaled(GuidanceGains g, double spring, double force) {
  for (double* k : {&g.k_c, &g.k_r, &g.k_f, &g.k_t, &g.k_o, &g.k_w, &g.k_d}) *k *= spring;
  for (double* k : {&g.k_g, &g.k_dir, &g.k_b}) *k *= force;
  g.v_g *= force / spring;  // a speed: metres per second scale as the lengths do
  return g;
}
}  // namespace

GuidanceGains gainsInScene(const GuidanceGains& g, const WorkspaceMapping& m) {
  return scaled(g, 1.0 / (m.scale * m.force_scale), 1.0 / m.force_scale);
}
GuidanceGains feltGains(const GuidanceGains& g, const WorkspaceMapping& m) {
  return scaled(g, m.scale * m.force_scale, m.force_scale);
}

}  // namespace ariadne::guidance
