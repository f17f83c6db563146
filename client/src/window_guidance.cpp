#include "window_guidance.h"

#include "ariadne/guidance/heading.h"

namespace ariadne::client {

std::vector<std::int32_t> descentChain(const Bundle& b, std::int32_t current_id) {
  std::int32_t c = -1;
  for (std::size_t i = 0; i < b.ids.size(); ++i)
    if (b.ids[i] == current_id) c = std::int32_t(i);
  std::vector<std::int32_t> chain;
  // Bounded: a window whose descent loops must not hang the network thread.
  for (int k = 0; c >= 0 && k < 4096; c = b.model.nextCell(c), ++k) chain.push_back(c);
  return chain;
}

void installWindow(Bundle& b, const wire::WindowAssembler& a, wire::Method method, const guidance::GuidanceGains& gains,
                   int dim, std::uint64_t session, double heading_radius) {
  b.ids.clear();
  b.model = a.build(&b.ids);
  b.cut = a.headingCut();
  std::vector<Eigen::Vector3d> path = method == wire::METHOD_PATH ? a.path() : std::vector<Eigen::Vector3d>{};
  if (heading_radius > 0) {
    if (!b.cut) throw std::invalid_argument("an SE2 window carries no heading_cut");
    b.model = guidance::headingInArc(b.model, heading_radius, *b.cut);
    for (auto& q : path) q = guidance::headingInArc(q, heading_radius, *b.cut);
  } else {
    b.cut.reset();  // names an SE2 window only
  }
  b.session = session;
  b.epoch = a.epoch();
  b.window = a.window();
  b.goal = b.model.goal;
  b.slice = a.slice();
  b.method = nullptr;
  if (method == wire::METHOD_CHANNELS) {
    b.channels.install(&b.model, gains);
    b.method = &b.channels;
  } else if (method == wire::METHOD_BALLS) {
    std::vector<Cell> cells;
    for (std::int32_t c : descentChain(b, a.currentCell())) cells.push_back(b.model.cells[std::size_t(c)]);
    if (!cells.empty()) {
      b.balls.install(cells, b.goal, dim, gains);
      b.method = &b.balls;
    }
  } else if (method == wire::METHOD_PATH) {
    if (path.size() >= 2) {
      b.path.install(path, gains);
      b.method = &b.path;
    }
  }
}

ViewChannel viewOf(const wire::WindowAssembler& a, const Bundle& b, wire::Method method, int dim) {
  ViewChannel c;
  c.epoch = b.epoch;
  c.window = b.window;
  c.goal = b.goal;
  c.cells.reserve(b.model.cells.size());
  for (std::size_t i = 0; i < b.model.cells.size(); ++i) {
    const Cell& m = b.model.cells[i];
    ViewCell v;
    v.id = b.idOf(std::int32_t(i));
    v.next = b.idOf(b.model.nextCell(std::int32_t(i)));
    v.centre = m.centre;
    v.size = m.size;
    v.potential = m.potential;
    v.cls = std::uint8_t(m.cls);
    c.cells.push_back(v);
  }
  if (method == wire::METHOD_PATH) c.path = a.path();
  if (method == wire::METHOD_BALLS && b.method == &b.balls)
    for (std::int32_t k : descentChain(b, a.currentCell())) {
      const Cell& m = b.model.cells[std::size_t(k)];
      c.balls.emplace_back(m.centre, m.width(dim));
    }
  for (const auto& m : a.movedObstacles()) c.moved.emplace_back(m.index, m.pose);
  return c;
}

}  // namespace ariadne::client
