#pragma once
// SE2 guidance measures the heading as an arc: θ times the robot's swing radius, unrolled once
// round from a cut the guidance never crosses. Then every method, gain and force works on three
// axes of metres, and the rotational part of a force is a push on a lever of that radius (its
// torque: the push times the radius). The scene's side is common/scene.h's headingInArc.
#include <span>
#include <vector>

#include "ariadne/common/scene.h"
#include "ariadne/guidance/cell_model.h"
#include "ariadne/guidance/mapping.h"

namespace ariadne::guidance {

using Vec3 = Eigen::Vector3d;

// θ (radians) brought into [cut, cut + 2π). Real-time safe.
double unrolledHeading(double theta, double cut) noexcept;

// The heading (radians) to unroll an SE2 model's turn at: a boundary no cell straddles, as far
// round as the model allows from every heading the guidance follows: the channel's cells, each
// of `headings` and, joined the short way round one to the next, each of `path`'s. Throws
// std::runtime_error naming the problem when those take every heading (a channel once round).
// Setup only.
double unrollCut(const CellModel& model, std::span<const double> headings, std::span<const double> path = {});

// An SE2 model (heading in radians on its third axis) measured in arc units at `radius` and
// unrolled from `cut`: a cell's heading is brought into [cut, cut + 2π), cells the cut separates
// are no longer neighbours. Setup only; throws std::invalid_argument for a model that is not 3-D
// or a radius that is not positive.
CellModel headingInArc(const CellModel& model, double radius, double cut);
// One cell, or one configuration (x, y, θ), measured the same way.
Cell headingInArc(Cell cell, double radius, double cut) noexcept;
Vec3 headingInArc(Vec3 q, double radius, double cut) noexcept;
// An SE2 scene's (radians) workspace mapping for the arc measure: x, y fit the workspace as a
// planar scene's do; the third axis is the stylus's yaw as the arc at the lever robotSwing / scale
// (device metres), 0 at init's heading, so a degree of stylus is a degree of robot. Throws
// std::invalid_argument as WorkspaceMapping::fit does.
WorkspaceMapping turningMapping(const Scene& scene, const DeviceCapabilities& caps, double force_scale = 1.0);
// Its lever: the robot's swing as the hand feels it, device metres.
double turningLever(const Scene& scene, const WorkspaceMapping& mapping) noexcept;
// q with its third axis brought into [lo, lo + period) (period > 0; else q). Real-time safe.
Vec3 headingInto(Vec3 q, double lo, double period) noexcept;
// Back: an arc-unit configuration as (x, y, θ) with θ in [-π, π). Real-time safe.
Vec3 headingInRadians(Vec3 q, double radius) noexcept;

}  // namespace ariadne::guidance
