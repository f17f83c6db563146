// Fuzz target: channel windows as the client reassembles them from chunks (docs/protocol.md,
// "Channel windows"). The input is a sequence of chunks, each a 2-byte little-endian length and that
// many bytes of a serialized ChannelUpdate, fed in order to a WindowAssembler for maze2d's box.
// Every time a window completes it is built, and installed on the client's guidance as
// client/src/window_guidance.cpp installWindow() does (channels on the model, balls on the chain of
// eq. 6 cells from the current cell, path on method 1's points), then ticked through the renderer
// at a few positions. The documented errors are expected: std::invalid_argument from a method's
// install() and from build() refusing a window with a non-finite or empty field, std::logic_error
// from build() of an incomplete window. Anything else, or a force the
// renderer lets out non-finite or above the device's limit, is a bug.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

#include "ariadne/guidance/ball_guidance.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/guidance/path_guidance.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/wire/channel_codec.h"
#include "fuzz_check.h"

using namespace ariadne;
using guidance::Vec3;

namespace {

const Vec3 kLo(0, 0, 0), kHi(1, 1, 0);  // configs/scenes/maze2d.xml
constexpr int kDim = 2;

struct Setup {
  DeviceCapabilities caps;
  guidance::WorkspaceMapping mapping = guidance::WorkspaceMapping::fit(kLo, kHi, kDim, caps);
  guidance::GuidanceGains gains = guidance::gainsInScene(guidance::GuidanceGains{}, mapping);
};
const Setup& setup() {
  static const Setup s;
  return s;
}

// Renders `method` at q moving with v for a few ticks: the output is finite and within the device.
void renderAt(guidance::GuidanceRenderer& r, const Vec3& q, const Vec3& v) {
  const double limit = setup().caps.max_force / setup().mapping.force_scale;
  for (int k = 0; k < 3; ++k) {
    const Vec3 f = r.render(q + k * 1e-3 * v, v, 1e-3);
    FUZZ_CHECK(f.allFinite());
    FUZZ_CHECK(f.norm() <= limit * (1 + 1e-9));
  }
}

// The places a user could be: each cell's centre and just beyond its faces (into the neighbours),
// the goal, the middle and corners of the box and a point outside it.
std::vector<Vec3> positions(const guidance::CellModel& m) {
  std::vector<Vec3> out{m.goal, (kLo + kHi) / 2, kLo, kHi, Vec3(-0.1, 1.2, 0)};
  for (std::size_t i = 0; i < m.cells.size() && i < 6; ++i) {
    const Cell& c = m.cells[i];
    out.push_back(c.centre);
    for (int a = 0; a < kDim; ++a) {
      Vec3 e = Vec3::Zero();
      e[a] = 0.55 * c.size[a];
      out.push_back(c.centre + e);
      out.push_back(c.centre - e);
    }
  }
  std::vector<Vec3> finite;  // a device reports finite positions only
  for (auto& q : out) {
    q.z() = 0;
    if (q.allFinite()) finite.push_back(q);
  }
  return finite;
}

void checkModel(const guidance::CellModel& m, const std::vector<std::int32_t>& ids) {
  const auto n = std::int32_t(m.cells.size());
  FUZZ_CHECK(m.dim == kDim && m.lo == kLo && m.hi == kHi);
  FUZZ_CHECK(ids.size() == m.cells.size());
  FUZZ_CHECK(std::set<std::int32_t>(ids.begin(), ids.end()).size() == ids.size());  // each model id once
  FUZZ_CHECK(m.adj_offset.size() == m.cells.size() + 1 && m.adj_offset.front() == 0);
  FUZZ_CHECK(m.adj_offset.back() == std::int32_t(m.adj.size()));
  for (std::size_t i = 0; i + 1 < m.adj_offset.size(); ++i) FUZZ_CHECK(m.adj_offset[i] <= m.adj_offset[i + 1]);
  for (std::int32_t j : m.adj) FUZZ_CHECK(j >= 0 && j < n);
  FUZZ_CHECK(m.goal_cell >= -1 && m.goal_cell < n);
  for (std::int32_t c = 0; c < n; ++c) {
    const std::int32_t next = m.nextCell(c);
    FUZZ_CHECK(next >= -1 && next < n);
  }
}

// What buildBundle() does with a complete window, then guidance at a few positions.
void useWindow(const wire::WindowAssembler& a, guidance::GuidanceRenderer& renderer) {
  std::vector<std::int32_t> ids;
  guidance::CellModel model;
  try {
    model = a.build(&ids);
  } catch (const std::invalid_argument&) {  // refused, naming the field: the client keeps its last window
    return;
  }
  checkModel(model, ids);
  // What build() accepts the guidance and the collision world can take.
  FUZZ_CHECK(model.goal.allFinite());
  for (const Cell& c : model.cells) {
    FUZZ_CHECK(c.centre.allFinite() && c.size.allFinite() && !std::isnan(c.potential));
    FUZZ_CHECK(c.potential != -std::numeric_limits<double>::infinity());
    for (int ax = 0; ax < kDim; ++ax) FUZZ_CHECK(c.size[ax] > 0);
  }
  const auto path = a.path();
  for (const Vec3& q : path) FUZZ_CHECK(q.allFinite());
  for (const auto& o : a.movedObstacles()) {  // whatever the quaternion, a rotation; a finite place
    const Eigen::Matrix3d R = o.pose.linear();
    FUZZ_CHECK(R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6);
    FUZZ_CHECK(o.pose.translation().allFinite());
  }
  const std::int32_t current = a.currentCell();

  guidance::ChannelGuidance channels;
  guidance::BallGuidance balls;
  guidance::PathGuidance pathGuidance;
  std::vector<guidance::GuidanceMethod*> methods;
  channels.install(&model, setup().gains);
  methods.push_back(&channels);
  std::vector<Cell> chain;
  std::int32_t c = -1;
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == current) c = std::int32_t(i);
  for (int k = 0; c >= 0 && k < 4096; c = model.nextCell(c), ++k) chain.push_back(model.cells[std::size_t(c)]);
  try {
    if (!chain.empty()) {
      balls.install(chain, model.goal, kDim, setup().gains);
      methods.push_back(&balls);
    }
  } catch (const std::invalid_argument&) {
  }
  try {
    if (path.size() >= 2) {
      pathGuidance.install(path, setup().gains);
      methods.push_back(&pathGuidance);
    }
  } catch (const std::invalid_argument&) {
  }
  const auto qs = positions(model);
  for (auto* m : methods) {
    renderer.replace(m);
    for (const Vec3& q : qs) renderAt(renderer, q, Vec3(0.05, -0.03, 0));
    // A walk along the descent from the first cell, as a user led by the channel would go.
    for (std::int32_t cell = 0, k = 0; cell >= 0 && cell < std::int32_t(model.size()) && k < 16;
         cell = model.nextCell(cell), ++k) {
      Vec3 q = model.cells[std::size_t(cell)].centre;
      q.z() = 0;
      if (q.allFinite()) renderAt(renderer, q, Vec3::Zero());
    }
  }
  renderer.replace(nullptr);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  wire::WindowAssembler a(kDim, kLo, kHi);
  guidance::GuidanceRenderer renderer;
  renderer.configure(setup().caps, setup().gains, 0.5, setup().mapping);
  std::size_t at = 0;
  while (at + 2 <= size) {
    const std::size_t n = std::size_t(data[at]) | std::size_t(data[at + 1]) << 8;
    at += 2;
    const std::size_t len = std::min(n, size - at);
    wire::ChannelUpdate u;
    const bool parsed = u.ParseFromArray(data + at, int(len));
    at += len;
    if (!parsed) continue;  // the client drops it as a malformed envelope
    const bool wasComplete = a.complete();
    const std::uint64_t epoch = a.epoch(), window = a.window();
    const auto r = a.add(u);
    using R = wire::WindowAssembler::Result;
    if (r == R::Complete) FUZZ_CHECK(a.complete() && a.epoch() == u.epoch() && a.window() == u.window());
    // A chunk of a newer window leaves the completed one readable, or evicts it when a third
    // window starts while the second is still in collection; it never completes one.
    if (r == R::Added && a.complete()) FUZZ_CHECK(wasComplete && a.epoch() == epoch && a.window() == window);
    if (r == R::Stale || r == R::Malformed || r == R::Duplicate) {
      FUZZ_CHECK(a.complete() == wasComplete && a.epoch() == epoch && a.window() == window);
    }
    if (!a.complete()) {
      bool threw = false;
      try {
        (void)a.build();
      } catch (const std::logic_error&) {
        threw = true;
      }
      FUZZ_CHECK(threw);
      FUZZ_CHECK(a.path().empty() && a.movedObstacles().empty() && a.currentCell() == -1);
    }
    if (r == R::Complete) useWindow(a, renderer);  // build() of a complete window throws nothing but its refusal
  }
  return 0;
}
