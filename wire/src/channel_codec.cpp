#include "ariadne/wire/channel_codec.h"
#include "ariadne/wire/convert.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <stdexcept>
#include <unordered_map>

#include "ariadne/common/scene.h"
#include "ariadne/wire/version.h"

namespace ariadne::wire {

namespace {

CellClass toWire(ariadne::CellClass c) {
  switch (c) {
    case ariadne::CellClass::Channel: return CELL_CHANNEL;
    case ariadne::CellClass::Free: return CELL_FREE;
    case ariadne::CellClass::Obstacle: return CELL_OBSTACLE;
  }
  return CELL_OBSTACLE;
}

}  // namespace

std::vector<Envelope> encodeWindow(const guidance::CellModel& m, std::span<const std::int32_t> ids,
                                   const WindowInfo& info, std::span<const Eigen::Vector3d> path,
                                   std::span<const MovedObstacle> moved) {
  const std::size_t budget = kMaxDatagram - kTagBytes;
  auto fresh = [&] {
    Envelope e;
    e.set_protocol_version(kProtocolVersion);
    e.set_session_id(info.session_id);
    e.set_seq(std::numeric_limits<std::uint64_t>::max());  // sized at its widest; the sender sets it
    auto* u = e.mutable_channel();
    u->set_epoch(info.epoch);
    u->set_window(info.window);
    u->set_chunk(std::numeric_limits<std::uint32_t>::max());
    u->set_chunks(std::numeric_limits<std::uint32_t>::max());
    u->set_current_cell(info.current_cell);
    u->set_goal_cell(m.goal_cell);
    toWire(u->mutable_goal(), m.goal);
    u->set_echo_device_time_ns(std::numeric_limits<std::int64_t>::min());
    return e;
  };
  std::vector<Envelope> out{fresh()};
  for (const auto& o : moved) {
    auto* r = out.back().mutable_channel()->add_obstacles();
    r->set_index(o.index);
    toWire(r->mutable_xyz(), o.pose.translation());
    const Eigen::Quaterniond q(o.pose.rotation());
    r->set_qx(q.x()), r->set_qy(q.y()), r->set_qz(q.z()), r->set_qw(q.w());
  }
  if (info.slice) toWire(out.back().mutable_channel()->mutable_slice(), *info.slice);
  if (info.heading_cut) out.back().mutable_channel()->set_heading_cut(*info.heading_cut);
  if (out.back().ByteSizeLong() > budget) throw std::invalid_argument("too many moved obstacles for one datagram");
  for (const auto& q : path) {
    toWire(out.back().mutable_channel()->add_path(), q);
    if (out.back().ByteSizeLong() > budget) {
      out.back().mutable_channel()->mutable_path()->RemoveLast();
      out.push_back(fresh());
      toWire(out.back().mutable_channel()->add_path(), q);
    }
  }
  for (std::int32_t id : ids) {
    if (id < 0 || std::size_t(id) >= m.size())
      throw std::invalid_argument("window cell " + std::to_string(id) + " is not in the model");
    CellRecord r;
    const Cell& c = m.cells[std::size_t(id)];
    r.set_id(id);
    toWire(r.mutable_centre(), c.centre);
    toWire(r.mutable_size(), c.size);
    r.set_potential(c.potential);
    r.set_cls(toWire(c.cls));
    for (std::int32_t j : m.neighbours(id)) r.add_neighbours(j);
    *out.back().mutable_channel()->add_cells() = r;
    if (out.back().ByteSizeLong() > budget) {
      out.back().mutable_channel()->mutable_cells()->RemoveLast();
      if (out.back().channel().cells_size() == 0 && out.back().channel().path_size() == 0)
        throw std::invalid_argument("cell " + std::to_string(id) + " alone does not fit in one datagram");
      out.push_back(fresh());
      *out.back().mutable_channel()->add_cells() = r;
    }
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].set_seq(0);
    out[k].mutable_channel()->set_chunk(std::uint32_t(k));
    out[k].mutable_channel()->set_chunks(std::uint32_t(out.size()));
    out[k].mutable_channel()->set_echo_device_time_ns(0);
  }
  return out;
}

WindowAssembler::WindowAssembler(int dim, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
    : dim_(dim), lo_(lo), hi_(hi) {}

WindowAssembler::Result WindowAssembler::add(const ChannelUpdate& u) {
  if (u.chunks() == 0 || u.chunk() >= u.chunks() || u.chunks() > 4096) return Result::Malformed;
  const std::uint64_t e = u.epoch(), w = u.window();
  if (any_done_ && !before(done_epoch_, done_window_, e, w))
    return e == done_epoch_ && w == done_window_ ? Result::Duplicate : Result::Stale;
  Slot* slot = nullptr;
  for (Slot& s : slots_)
    if (s.used && s.epoch == e && s.window == w) slot = &s;
  if (!slot) {
    // An unused slot, else the older of the two if this window is newer than it.
    Slot& older = !slots_[0].used                                                                ? slots_[0]
                  : !slots_[1].used                                                              ? slots_[1]
                  : before(slots_[0].epoch, slots_[0].window, slots_[1].epoch, slots_[1].window) ? slots_[0]
                                                                                                 : slots_[1];
    if (older.used && before(e, w, older.epoch, older.window)) return Result::Stale;
    if (done_ >= 0 && &older == &slots_[done_]) done_ = -1;
    older = Slot{true, e, w, u.chunks(), 0, std::vector<char>(u.chunks(), 0), std::vector<ChannelUpdate>(u.chunks())};
    slot = &older;
  } else if (u.chunks() != slot->chunks) {
    return Result::Malformed;
  }
  if (slot->have[u.chunk()]) return Result::Duplicate;
  slot->have[u.chunk()] = 1;
  slot->parts[u.chunk()] = u;
  if (++slot->received < slot->chunks) return Result::Added;
  // Complete: the other slot, older, is of no more use; a newer one in collection stays.
  done_ = int(slot - slots_);
  any_done_ = true;
  done_epoch_ = e;
  done_window_ = w;
  Slot& other = slots_[1 - done_];
  if (other.used && before(other.epoch, other.window, e, w)) other = Slot{};
  return Result::Complete;
}

const WindowAssembler::Slot& WindowAssembler::ready() const {
  if (done_ < 0) throw std::logic_error("window is not complete");
  return slots_[done_];
}

// The completed slot, else the newer of those in collection (nullptr before any chunk).
const WindowAssembler::Slot* WindowAssembler::shown() const noexcept {
  if (done_ >= 0) return &slots_[done_];
  const Slot& a = slots_[0];
  const Slot& b = slots_[1];
  if (!a.used || !b.used) return a.used ? &a : b.used ? &b : nullptr;
  return before(a.epoch, a.window, b.epoch, b.window) ? &b : &a;
}

std::uint64_t WindowAssembler::epoch() const noexcept { return shown() ? shown()->epoch : 0; }

std::uint64_t WindowAssembler::window() const noexcept { return shown() ? shown()->window : 0; }

namespace {

bool finite(const Vec3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

// %g, and "nan" whatever its sign bit (0/0 on x86 sets it).
std::string number(double v) {
  if (std::isnan(v)) return "nan";
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// What the guidance and the client's collision world may take: finite coordinates, cells of
// positive extent on the scene's axes, potentials that are numbers (+inf: unreachable).
// Throws std::invalid_argument naming the first bad field (the caller knows the window).
void checkWindow(const std::vector<ChannelUpdate>& parts, int dim) {
  const auto refuse = [](const std::string& what) { throw std::invalid_argument(what); };
  const ChannelUpdate& first = parts.front();
  if (!finite(first.goal())) refuse("goal is not finite");
  for (const auto& o : first.obstacles())
    if (!finite(o.xyz())) refuse("moved obstacle " + std::to_string(o.index()) + ": position is not finite");
  if (first.has_slice() && !fromWire(first.slice())) refuse("slice is not a unit quaternion");
  if (first.has_heading_cut() && !(std::fabs(first.heading_cut()) <= kPi + 1e-12))
    refuse("heading_cut is not a heading in [-pi, pi]");
  for (std::size_t k = 0; k < parts.size(); ++k) {
    for (const auto& q : parts[k].path())
      if (!finite(q)) refuse("chunk " + std::to_string(k) + ": a path point is not finite");
    for (const auto& r : parts[k].cells()) {
      const std::string cell = "cell " + std::to_string(r.id()) + ": ";
      if (!finite(r.centre())) refuse(cell + "centre is not finite");
      const Vec3& z = r.size();
      if (!finite(z)) refuse(cell + "size is not finite");
      const double size[3] = {z.x(), z.y(), z.z()};
      for (int a = 0; a < 3; ++a)
        if (a < dim ? !(size[a] > 0) : size[a] < 0)
          refuse(cell + "size " + number(size[a]) + " on axis " + std::to_string(a));
      if (std::isnan(r.potential()) || r.potential() == -std::numeric_limits<double>::infinity())
        refuse(cell + "potential " + number(r.potential()));
    }
  }
}

}  // namespace

guidance::CellModel WindowAssembler::build(std::vector<std::int32_t>* ids) const {
  const std::vector<ChannelUpdate>& parts = ready().parts;
  checkWindow(parts, dim_);
  guidance::CellModel m;
  m.dim = dim_;
  m.lo = lo_;
  m.hi = hi_;
  std::unordered_map<std::int32_t, std::int32_t> local;
  std::vector<const CellRecord*> records;
  for (const auto& p : parts)
    for (const auto& r : p.cells())
      if (local.emplace(r.id(), std::int32_t(records.size())).second) records.push_back(&r);
  const ChannelUpdate& first = parts.front();
  m.goal = fromWire(first.goal());
  for (const CellRecord* r : records) {
    Cell c;
    c.centre = fromWire(r->centre());
    c.size = fromWire(r->size());
    c.potential = r->potential();
    c.cls = r->cls() == CELL_CHANNEL ? ariadne::CellClass::Channel
            : r->cls() == CELL_FREE  ? ariadne::CellClass::Free
                                     : ariadne::CellClass::Obstacle;
    c.transparency = c.cls == ariadne::CellClass::Obstacle ? 0.0 : 1.0;
    m.cells.push_back(c);
    for (std::int32_t j : r->neighbours()) {
      const auto it = local.find(j);
      if (it != local.end()) m.adj.push_back(it->second);
    }
    m.adj_offset.push_back(std::int32_t(m.adj.size()));
    if (ids) ids->push_back(r->id());
  }
  const auto g = local.find(first.goal_cell());
  m.goal_cell = g == local.end() ? -1 : g->second;
  return m;
}

}  // namespace ariadne::wire

namespace ariadne::wire {

std::vector<Eigen::Vector3d> WindowAssembler::path() const {
  std::vector<Eigen::Vector3d> out;
  if (!complete()) return out;
  for (const auto& part : ready().parts)
    for (const auto& p : part.path()) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

std::vector<MovedObstacle> WindowAssembler::movedObstacles() const {
  std::vector<MovedObstacle> out;
  if (!complete()) return out;
  for (const auto& o : ready().parts.front().obstacles()) {
    MovedObstacle m;
    m.index = o.index();
    Eigen::Quaterniond q(o.qw(), o.qx(), o.qy(), o.qz());
    // A zero or non-finite quaternion is no orientation. stableNorm: normalized() squares, so an
    // infinite one became NaN and a tiny one (squares below 1e-308) no unit one (tests/fuzz/fuzz_window).
    const double n = q.coeffs().stableNorm();
    if (!q.coeffs().allFinite() || !(n > 0)) q = Eigen::Quaterniond::Identity();
    else q.coeffs() /= n;
    m.pose.linear() = q.toRotationMatrix();
    m.pose.translation() = Eigen::Vector3d(o.xyz().x(), o.xyz().y(), o.xyz().z());
    out.push_back(m);
  }
  return out;
}

std::optional<double> WindowAssembler::headingCut() const {
  if (!complete() || !ready().parts.front().has_heading_cut()) return std::nullopt;
  return ready().parts.front().heading_cut();
}

std::optional<Eigen::Quaterniond> WindowAssembler::slice() const {
  if (!complete() || !ready().parts.front().has_slice()) return std::nullopt;
  return fromWire(ready().parts.front().slice());
}

std::int32_t WindowAssembler::currentCell() const noexcept {
  return complete() ? slots_[done_].parts.front().current_cell() : -1;
}

bool sameMoves(const std::vector<MovedObstacle>& a, const std::vector<MovedObstacle>& b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].index != b[i].index || !a[i].pose.isApprox(b[i].pose, 1e-12)) return false;
  return true;
}

}  // namespace ariadne::wire
