// The windows of the local channel a session is sent: what they hold, when a new one is due,
// and the sending (docs/protocol.md, Windows). Network thread.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include "ariadne/guidance/mapping.h"
#include "ariadne/wire/channel_codec.h"
#include "sessions.h"

namespace ariadne::server {

// The cells ahead of the user along the descent, with every neighbour of them: at least
// window_ahead cells, and as far as the link needs (Lookahead), at most window_max_cells.
void Sessions::makeWindow(Session& s, const Snapshot& snap, std::int32_t cur) {
  s.chain.clear();
  s.reach.clear();
  std::set<std::int32_t> ids;
  const auto& model = snap->model;
  const double want = cfg_.window_margin * s.ahead.need();
  double d = 0;
  for (std::int32_t c = cur, k = 0; c >= 0; c = model.nextCell(c), ++k) {
    if (k > 0)
      d += guidance::sceneNorm(model.cells[std::size_t(c)].centre - model.cells[std::size_t(s.chain.back())].centre,
                               model.dim);
    s.chain.push_back(c);
    s.reach.push_back(d);
    ids.insert(c);
    // Two rings of neighbours where the user may be before the next window lands (a hand that
    // overshoots a bend goes one cell beyond the first ring), one beyond.
    for (std::int32_t j : model.neighbours(c)) {
      ids.insert(j);
      if (k == 0 || d <= want)
        for (std::int32_t i : model.neighbours(j)) ids.insert(i);
    }
    if (c == model.goal_cell || k + 1 >= cfg_.window_max_cells || (k >= cfg_.window_ahead && d >= want)) break;
  }
  s.ids.assign(ids.begin(), ids.end());
  s.window_no = s.window_epoch == snap.epoch && s.window_sent ? s.window_no + 1 : 0;
  s.window_epoch = snap.epoch;
  s.window_sent = true;
  s.window_made = Clock::now();
}

// A new window when the model changed, the user left the window, or (a window the cell minimum
// sized) went window_refresh cells along, or (one the link sized) has less left ahead than the
// link needs with half the margin: the next lands before the user reaches the end of this one.
// A user in a neighbour of the chain gets a chain from there at most once a round trip: on a
// long link one window per pose would supersede each other before any arrived whole.
bool Sessions::windowDue(const Session& s, const Snapshot& snap, std::int32_t cur, bool client_has) const {
  if (!s.window_sent || s.window_epoch != snap.epoch) return true;
  const auto it = std::find(s.chain.begin(), s.chain.end(), cur);
  if (it == s.chain.end()) {
    if (!std::binary_search(s.ids.begin(), s.ids.end(), cur)) return true;
    return Clock::now() - s.window_made > std::chrono::duration<double>(std::max(s.ahead.rttS(), s.ahead.resendS()));
  }
  const std::size_t at = std::size_t(it - s.chain.begin());
  // The window in flight is not replaced for being short while the client has not reported it
  // whole: on a lossy long link a new one each interval would supersede each before it came
  // whole (each copy fills the gaps of the last).
  if (!client_has && Clock::now() - s.window_made < std::chrono::duration<double>(2 * s.ahead.rttS())) return false;
  if (s.sized_by_cells && int(at) >= cfg_.window_refresh) return true;
  if (s.chain.back() == snap->model.goal_cell) return false;
  if (s.reach.back() - s.reach[at] >= 0.5 * (1 + cfg_.window_margin) * s.ahead.need()) return false;
  // Short of what the link needs: a new window, unless this one is as long as one may be and
  // the user has not moved along it, and not more than once a re-send interval while the
  // user speeds up.
  if (at == 0 && int(s.chain.size()) >= cfg_.window_max_cells) return false;
  return Clock::now() - s.window_made > std::chrono::duration<double>(s.ahead.resendS());
}

void Sessions::sendWindow(Session& s, const Snapshot& snap, std::int32_t cur, std::int64_t echo) {
  auto chunks = wire::encodeWindow(
      snap->model, s.ids, wire::WindowInfo{s.id, s.window_epoch, s.window_no, cur, snap->slice, snap->heading_cut},
      s.method == wire::METHOD_PATH ? std::span<const Eigen::Vector3d>(snap->path) : std::span<const Eigen::Vector3d>(),
      snap->moved);
  for (auto& e : chunks) {
    e.mutable_channel()->set_echo_device_time_ns(echo);
    send(s, e, wire::Stream::Channel);
  }
  spdlog::debug("session {}: window {} of epoch {}, {} cells in {} chunks (need {:.3f} m ahead)", s.id, s.window_no,
                s.window_epoch, s.ids.size(), chunks.size(), s.ahead.need());
  s.window_at = Clock::now();
  ++s.windows;
  totals_.update([](ServerTotals& t) { ++t.windows; });
}

}  // namespace ariadne::server
