// The periodic heading of SE2 scenes: wrapping and the guidance's arc measure (scene.h).
#include <cmath>
#include <stdexcept>

#include "ariadne/common/scene.h"

namespace ariadne {

Eigen::Vector3d wrapped(const Scene& scene, Eigen::Vector3d q) noexcept {
  const int a = scene.periodicAxis();
  if (a < 0) return q;
  if (scene.heading_scale == 1.0 && scene.lo[a] == -kPi) {
    q[a] = wrapAngle(q[a]);  // as loaded: exactly the planner's wrap
    return q;
  }
  q[a] = wrapInto(q[a], scene.lo[a], 2 * kPi * scene.heading_scale);
  return q;
}

double wrapInto(double x, double lo, double period) noexcept {
  if (!std::isfinite(x)) return x;
  double t = std::fmod(x - lo, period);
  if (t < 0) t += period;
  if (t >= period) t -= period;
  return lo + t;
}

Scene headingInArc(const Scene& scene, double radius, double cut) {
  if (scene.topology() != Space::SE2) throw std::invalid_argument("headingInArc: the scene is not SE2");
  if (!(radius > 0) || !std::isfinite(radius) || !std::isfinite(cut))
    throw std::invalid_argument("headingInArc: the radius must be > 0 and the cut finite");
  Scene a = scene;
  a.heading_scale = radius * scene.heading_scale;
  const double c = wrapAngle(cut) * radius;
  a.lo.z() = c;
  a.hi.z() = c + 2 * kPi * radius;
  a.init.z() = scene.init.z() * radius;
  a.goal.z() = scene.goal.z() * radius;
  a.init = wrapped(a, a.init);
  a.goal = wrapped(a, a.goal);
  return a;
}

}  // namespace ariadne
