#include "sessions.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "ariadne/guidance/heading.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/wire/convert.h"
#include "ariadne/wire/handshake.h"

namespace ariadne::server {

using wire::fromWire;
using wire::toWire;

namespace {
// At most `bytes` of s, cut before a UTF-8 continuation byte so that no character is split.
std::string utf8Prefix(const std::string& s, std::size_t bytes) {
  if (s.size() <= bytes) return s;
  std::size_t n = bytes;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}
}  // namespace

void Totals::count(wire::FrameStatus st) {
  std::lock_guard<std::mutex> l(m_);
  switch (st) {
    case wire::FrameStatus::Forged:
    case wire::FrameStatus::TooShort: ++t_.forged; break;
    case wire::FrameStatus::Replayed: ++t_.replayed; break;
    case wire::FrameStatus::Malformed:
    case wire::FrameStatus::VersionMismatch: ++t_.malformed; break;
    case wire::FrameStatus::Oversized: ++t_.oversized; break;
    case wire::FrameStatus::Ok: break;
  }
}

Sessions::Sessions(const Scene& scene, const std::string& scene_file, const ServerConfig& cfg,
                   wire::ServerTransport& transport, PlanPool& plans)
    : scene_(scene), scene_file_(scene_file), cfg_(cfg), transport_(transport), plans_(plans) {
  scene_sha_ = wire::sha256File(scene_file);
  handshake_.setKey(cfg.key);
}

void Sessions::send(Session& s, wire::Envelope& e, wire::Stream stream) {
  transport_.send(s.peer, stream, s.link.pack(e));
  totals_.update([](ServerTotals& t) { ++t.datagrams_out; });
}

void Sessions::refuse(wire::PeerId to, wire::RefusalCode code, const std::string& reason) {
  wire::Envelope e;
  wire::makeRefused(code, reason, e);
  transport_.send(to, wire::Stream::Control, handshake_.pack(e));
  totals_.update([](ServerTotals& t) { ++t.refused; });
}

wire::SceneSummary Sessions::summary(const guidance::WorkspaceMapping& mapping) const {
  wire::SceneSummary sum;
  sum.set_name(scene_.name);
  sum.set_dim(std::uint32_t(scene_.dim));
  toWire(sum.mutable_lo(), scene_.lo);
  toWire(sum.mutable_hi(), scene_.hi);
  toWire(sum.mutable_init(), scene_.init);
  toWire(sum.mutable_goal(), scene_.goal);
  sum.set_workspace_scale(mapping.scale);
  toWire(sum.mutable_workspace_offset(), mapping.offset);
  sum.set_force_scale(mapping.force_scale);
  sum.set_file(scene_file_);
  sum.set_sha256(scene_sha_);
  sum.set_obstacles(std::uint32_t(scene_.obstacles.size()));
  return sum;
}

namespace {
std::int64_t steadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}
// "10.0.0.1:7700" → "10.0.0.1"; a DDS client's name stays whole.
std::string hostOf(const std::string& name) {
  const auto colon = name.rfind(':');
  return colon == std::string::npos || name.rfind("dds ", 0) == 0 ? name : name.substr(0, colon);
}
}  // namespace

// Whether a Hello with a valid cookie may open a session: not a copy or a replay of an attempt
// that opened one (a copy gets its Welcome again), not older than the source's live session.
bool Sessions::fresh(const wire::Hello& h, wire::PeerId peer, std::int64_t now_ns) {
  if (const auto opened = hellos_.find(h.client_nonce(), now_ns)) {
    auto it = sessions_.find(*opened);
    if (it != sessions_.end() && it->second.peer == peer) {  // a copy: the same answer, idempotent
      it->second.welcome.mutable_welcome()->set_echo_ns(h.echo_ns());
      transport_.send(peer, wire::Stream::Control, handshake_.pack(it->second.welcome));
    } else {
      totals_.update([](ServerTotals& t) { ++t.replayed; });
    }
    return false;
  }
  const auto live = by_peer_.find(peer);
  if (live == by_peer_.end()) return true;
  Session& s = sessions_.at(live->second);
  if (h.attempt_time_us() <= s.attempt_us) {  // older than the session, or reordered: it opens nothing
    totals_.update([](ServerTotals& t) { ++t.replayed; });
    spdlog::debug("session {}: an older Hello from {} ignored", s.id, s.address);
    return false;
  }
  if (h.resume_session() == s.id) {  // the client lost the link for a while; the session is still here
    s.last_heard = Clock::now();
    return false;
  }
  closeSession(s.id, "replaced by the client's newer Hello", true);  // the source stays, for the new one
  return true;
}

// The checks before a session opens; refuses and returns false when one fails. `mapping` fits
// the scene into this client's device.
bool Sessions::admissible(const wire::Hello& h, wire::PeerId peer, guidance::WorkspaceMapping& mapping) {
  try {
    mapping = scene_.topology() == Space::SE2
                  ? guidance::turningMapping(scene_, wire::capsOf(h))
                  : guidance::WorkspaceMapping::fit(scene_.lo, scene_.hi, scene_.dim, wire::capsOf(h));
  } catch (const std::invalid_argument& ex) {
    refuse(peer, wire::REFUSAL_DEVICE, std::string("device capabilities: ") + ex.what());
    return false;
  }
  if (int(sessions_.size()) >= cfg_.max_sessions) {
    refuse(peer, wire::REFUSAL_FULL, "server full (" + std::to_string(cfg_.max_sessions) + " sessions)");
    return false;
  }
  const std::string host = hostOf(transport_.peerName(peer));
  const auto same = std::count_if(sessions_.begin(), sessions_.end(),
                                  [&](const auto& kv) { return hostOf(kv.second.address) == host; });
  if (same >= cfg_.max_sessions_per_source) {
    spdlog::warn("refused {}: {} sessions from {} already", transport_.peerName(peer), same, host);
    refuse(peer, wire::REFUSAL_LIMIT,
           "this source holds " + std::to_string(same) + " sessions, the limit per source (max_sessions_per_source)");
    return false;
  }
  if (plans_.full()) {  // planning is behind: say so rather than queue without bound
    refuse(peer, wire::REFUSAL_BUSY, "server busy, try again");
    return false;
  }
  return true;
}

// Nothing is kept for a Hello before it brings back a cookie for its source: a flood from any
// number of sources costs a tag check each and, for a Hello under the key, a Challenge.
void Sessions::onHello(const wire::Envelope& e, wire::PeerId peer) {
  const auto& h = e.hello();
  if (h.protocol_version() != wire::kProtocolVersion) {
    spdlog::warn("refused {}: protocol version {}, this server speaks {}", transport_.peerName(peer),
                 h.protocol_version(), wire::kProtocolVersion);
    refuse(peer, wire::REFUSAL_VERSION,
           "protocol version " + std::to_string(h.protocol_version()) + " is not this server's version " +
               std::to_string(wire::kProtocolVersion));
    return;
  }
  if (h.client_nonce().size() != wire::kNonceBytes) {
    refuse(peer, wire::REFUSAL_BAD_HELLO, "hello without a 16-byte nonce");
    return;
  }
  const std::int64_t now = steadyNs();
  const std::string source = transport_.peerName(peer);
  if (!cookies_.valid(h.cookie(), source, now)) {
    wire::Envelope c;
    wire::makeChallenge(h, cookies_.make(source, now), c);
    transport_.send(peer, wire::Stream::Control, handshake_.pack(c));
    totals_.update([](ServerTotals& t) { ++t.challenges; });
    return;
  }
  if (!fresh(h, peer, now)) return;
  guidance::WorkspaceMapping mapping;
  if (admissible(h, peer, mapping)) open(h, peer, mapping, now);
}

void Sessions::open(const wire::Hello& h, wire::PeerId passing, const guidance::WorkspaceMapping& mapping,
                    std::int64_t now_ns) {
  const wire::PeerId peer = transport_.adopt(passing);
  if (peer == 0) {
    refuse(passing, wire::REFUSAL_FULL, "the transport holds no more sources");
    return;
  }
  const std::uint64_t id = next_id_;
  if (!hellos_.remember(h.client_nonce(), id, now_ns)) {
    transport_.forget(peer);
    refuse(passing, wire::REFUSAL_BUSY, "too many new sessions in the last two minutes, try again");
    return;
  }
  ++next_id_;
  Session s;
  s.id = id;
  s.peer = peer;
  s.method = h.method();
  // The hand's top speed as the client says it (m/s at the device), in scene m/s; a figure no
  // hand reaches is not taken.
  const double top = h.caps().max_speed();
  s.ahead = Lookahead(cfg_.resend_ms * 1e-3, std::isfinite(top) && top > 0 && top <= 10 ? top * mapping.scale : 0);
  s.last_heard = Clock::now();
  s.opened_at = s.last_heard;
  s.client_name = utf8Prefix(h.client_name(), 64);
  s.address = transport_.peerName(peer);
  s.attempt_us = h.attempt_time_us();
  const wire::Nonce server_nonce = wire::randomNonce();
  if (cfg_.key) s.link.setKey(wire::serverSessionKey(*cfg_.key, h, server_nonce));
  s.link.setSession(s.id);
  wire::makeWelcome(h, s.id, server_nonce, cfg_.update_period_us, summary(mapping), s.welcome);
  s.welcome.mutable_welcome()->set_static_world(cfg_.static_world);
  transport_.send(peer, wire::Stream::Control, handshake_.pack(s.welcome));
  spdlog::info("session {} opened for {} ({}, method {})", s.id, s.address, s.client_name, wire::Method_Name(s.method));
  by_peer_[peer] = s.id;
  plans_.post(Job{Job::Open, s.id, {}, {}, 0, s.method});
  sessions_.emplace(s.id, std::move(s));
  totals_.update([](ServerTotals& t) { ++t.sessions; });
}

void Sessions::closeSession(std::uint64_t id, const char* why, bool keep_source) {
  auto it = sessions_.find(id);
  if (it == sessions_.end()) return;
  spdlog::info("session {} closed: {}", id, why);
  by_peer_.erase(it->second.peer);
  if (!keep_source) transport_.forget(it->second.peer);
  sessions_.erase(it);
  plans_.post(Job{Job::Close, id});
}

void Sessions::onPose(Session& s, const wire::Pose& p) {
  totals_.update([](ServerTotals& t) { ++t.poses; });
  ++s.poses;
  if (p.has_link_rtt_ms() && std::isfinite(p.link_rtt_ms()) && p.link_rtt_ms() >= 0) s.rtt_ms = p.link_rtt_ms();
  s.ahead.onPose(guidance::sceneNorm(fromWire(p.velocity()), scene_.dim),
                 p.has_link_rtt_ms() ? std::optional<double>(p.link_rtt_ms()) : std::nullopt,
                 p.has_link_quality() ? std::optional<double>(p.link_quality()) : std::nullopt, p.device_time_ns(),
                 Clock::now());
  if (p.has_link_quality() && p.link_quality() >= 0 && p.link_quality() <= 1) s.link_quality = p.link_quality();
  const auto snap = plans_.snapshot(s.id);
  wire::Envelope hb;
  hb.mutable_heartbeat()->set_device_time_ns(p.device_time_ns());
  hb.mutable_heartbeat()->set_epoch(snap.epoch);
  send(s, hb, wire::Stream::Pose);  // the answer first: the round trip is timed from it
  if (snap) followOrientation(s, snap, p);
  if (!snap || !snap->solved) return;
  const Eigen::Vector3d q = fromWire(p.position());
  const std::int32_t hint = p.cell() >= 0 && std::size_t(p.cell()) < snap->model.size() ? p.cell() : s.cell;
  const std::int32_t cur = snap->model.locate(q, hint);
  if (cur < 0) return;
  s.cell = cur;
  // Out of the refined corridor (an undecided cell, or one the model cannot lead on from): the
  // worker refines from here, and the new model comes as a new epoch and window.
  if (snap->refinable(cur) && s.refine_epoch != snap.epoch) {
    s.refine_epoch = snap.epoch;
    plans_.post(Job{Job::Refine, s.id, q});
  }
  const bool clientHas = p.has_window() && p.epoch() == s.window_epoch && p.window() == s.window_no;
  if (windowDue(s, snap, cur, clientHas)) {
    makeWindow(s, snap, cur);
    sendWindow(s, snap, cur, p.device_time_ns());
    return;
  }
  if (!clientHas && Clock::now() - s.window_at > std::chrono::duration<double>(s.ahead.resendS()))
    sendWindow(s, snap, s.chain.empty() ? cur : s.chain.front(), p.device_time_ns());
}

// SE3: an object turned beyond the step from the plan's slice asks for a plan at its
// orientation (the worker keeps one such request a session, the newest): once an epoch and at
// most every kSliceInterval, so that a client turning back and forth at the pose rate cannot
// keep the worker re-planning for it (a turn of 50°/s in 5° steps still gets every slice), and
// again after half a second should a request have been dropped. A quaternion that is no
// rotation is ignored, and counted.
void Sessions::followOrientation(Session& s, const Snapshot& snap, const wire::Pose& p) {
  if (!p.has_orientation() || !snap->slice) return;
  const auto o = wire::fromWire(p.orientation());
  if (!o) {
    if (s.bad_orientations++ == 0)
      spdlog::warn("session {}: a pose's orientation is no unit quaternion: ignored", s.id);
    return;
  }
  if (o->angularDistance(*snap->slice) <= plans_.sliceStepRad()) return;
  const auto now = Clock::now();
  if (now - s.orient_at < kSliceInterval) return;
  if (s.orient_epoch == snap.epoch && now - s.orient_at < std::chrono::milliseconds(500)) return;
  s.orient_epoch = snap.epoch;
  s.orient_at = now;
  plans_.post(Job{Job::Orient, s.id, rpyOf(o->toRotationMatrix())});
}

void Sessions::onMoveObstacle(Session& s, const wire::MoveObstacle& m) {
  if (cfg_.static_world) {  // the clients were promised a world that does not move
    refuseRequest(s, "this server's world is static (static_world): no obstacle moves");
    return;
  }
  if (!fromWire(m.xyz()).allFinite() || !fromWire(m.rpy()).allFinite()) {
    refuseRequest(s, "obstacle move with a non-finite number");
    return;
  }
  if (m.obstacle() >= scene_.obstacles.size()) {
    refuseRequest(s, "no obstacle " + std::to_string(m.obstacle()) + " (the scene has " +
                         std::to_string(scene_.obstacles.size()) + ")");
    return;
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = fromWire(m.xyz());
  pose.linear() = (Eigen::AngleAxisd(m.rpy().z(), Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(m.rpy().y(), Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(m.rpy().x(), Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  spdlog::info("session {}: obstacle {} moves to ({}, {}, {})", s.id, m.obstacle(), m.xyz().x(), m.xyz().y(),
               m.xyz().z());
  plans_.post(Job{Job::Obstacle, s.id, {}, pose, m.obstacle()});
}

void Sessions::onStats(Session& s) {
  wire::Envelope r;
  auto* st = r.mutable_stats();
  const auto& c = s.link.counters();
  st->set_poses_received(c.received);
  st->set_updates_sent(c.sent);
  st->set_dropped_forged(c.forged);
  st->set_dropped_replayed(c.replayed);
  st->set_dropped_malformed(c.malformed + c.version);
  st->set_dropped_oversized(c.oversized);
  st->set_windows_sent(s.windows);
  st->set_epoch(plans_.snapshot(s.id).epoch);
  send(s, r, wire::Stream::Control);
}

void Sessions::onSession(Session& s, const wire::Envelope& e) {
  s.last_heard = Clock::now();
  switch (e.body_case()) {
    case wire::Envelope::kPose: onPose(s, e.pose()); break;
    case wire::Envelope::kSetGoal: {
      const Eigen::Vector3d g = fromWire(e.set_goal().goal());
      if (!g.allFinite()) {
        refuseRequest(s, "goal with a non-finite coordinate");
        break;
      }
      spdlog::info("session {}: new goal ({}, {}, {})", s.id, g.x(), g.y(), g.z());
      plans_.post(Job{Job::Goal, s.id, g});
      break;
    }
    case wire::Envelope::kMoveObstacle: onMoveObstacle(s, e.move_obstacle()); break;
    case wire::Envelope::kSetMethod:
      s.method = e.set_method().method();
      plans_.post(Job{Job::Method, s.id, {}, {}, 0, s.method});
      break;
    case wire::Envelope::kStats: onStats(s); break;
    case wire::Envelope::kBye: closeSession(s.id, "bye"); break;
    default: break;
  }
}

void Sessions::onDatagram(std::span<const std::uint8_t> d, wire::PeerId peer) {
  wire::Envelope e;
  if (peer == 0) {  // the transport could not name the sender
    totals_.count(wire::FrameStatus::Forged);
    return;
  }
  if (auto it = by_peer_.find(peer); it != by_peer_.end()) {
    Session& s = sessions_.at(it->second);
    const auto st = s.link.unpack(d, e);
    if (st == wire::FrameStatus::Ok) {
      onSession(s, e);
      return;
    }
    // A client that restarted on the same port says Hello under the pre-shared key.
    wire::Envelope h;
    if (handshake_.unpack(d, h, false) == wire::FrameStatus::Ok && h.body_case() == wire::Envelope::kHello) {
      s.link.counters().forged -= st == wire::FrameStatus::Forged ? 1 : 0;
      onHello(h, peer);
      return;
    }
    totals_.count(st);
    return;
  }
  const auto st = handshake_.unpack(d, e, false);
  if (st == wire::FrameStatus::VersionMismatch && e.body_case() == wire::Envelope::kHello) {
    onHello(e, peer);  // refuses with the reason
    return;
  }
  if (st != wire::FrameStatus::Ok) {
    totals_.count(st);
    return;
  }
  if (e.body_case() == wire::Envelope::kHello) onHello(e, peer);
  else totals_.count(wire::FrameStatus::Forged);  // not a session's, not a hello
}

void Sessions::handle(std::span<const std::uint8_t> d, wire::PeerId peer) {
  try {
    onDatagram(d, peer);
  } catch (const std::exception& ex) {
    spdlog::error("datagram from {} dropped: {}", transport_.peerName(peer), ex.what());
    totals_.count(wire::FrameStatus::Malformed);
  }
}

void Sessions::refuseRequest(Session& s, const std::string& reason) {
  spdlog::warn("session {}: request refused: {}", s.id, reason);
  wire::Envelope e;
  wire::makeRefused(wire::REFUSAL_REQUEST, reason, e);
  send(s, e, wire::Stream::Control);
}

void Sessions::housekeeping() {
  const auto now = Clock::now();
  // A round long overdue means this thread did not run (a stall, a debugger, a suspended VM):
  // nobody could be heard meanwhile, so that time does not count as their silence.
  const auto gap = now - last_round_;
  last_round_ = now;
  if (gap > std::chrono::milliseconds(500))
    for (auto& [id, s] : sessions_) s.last_heard += gap;
  std::vector<std::uint64_t> idle;
  for (auto& [id, s] : sessions_)
    if (now - s.last_heard > std::chrono::duration<double>(cfg_.session_timeout_s)) idle.push_back(id);
  for (auto id : idle) closeSession(id, "silent");
  for (auto& n : plans_.takeNotices())
    if (auto it = sessions_.find(n.session); it != sessions_.end()) refuseRequest(it->second, n.reason);
}

}  // namespace ariadne::server
