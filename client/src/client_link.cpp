#include "client_link.h"

#include "ariadne/guidance/heading.h"

#include "session_recorder.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "ariadne/common/error.h"
#include "ariadne/kautham/problem.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/wire/convert.h"
#include "window_guidance.h"

namespace ariadne::client {

namespace {
std::int64_t monotonicNs() { return haptic::MonotonicClock{}.now(); }
}  // namespace

namespace {
wire::HelloParams helloParams(const ClientConfig& cfg, const DeviceCapabilities& caps) {
  wire::HelloParams p;
  p.protocol_version = cfg.protocol_version;
  p.method = cfg.method;
  p.caps = caps;  // the server fits its workspace mapping to the device's
  return p;
}
}  // namespace

ClientLink::ClientLink(const ClientConfig& cfg, const DeviceCapabilities& caps)
    : cfg_(cfg),
      transport_(netsim::makeClientTransport(cfg.transport, cfg.impairment)),
      attempt_(helloParams(cfg, caps), cfg.key) {
  link_.setVersion(cfg.protocol_version);
  f_.coder = PoseCoder(cfg.pose_coding);
}

void ClientLink::sayHelloIfDue(std::int64_t now) {
  if (attempt_.due(now)) transport_->send(wire::Stream::Control, attempt_.copy(now));
}

bool ClientLink::takeWelcome(std::span<const std::uint8_t> d, std::int64_t now) {
  const wire::Answer a = attempt_.take(d, now);
  switch (a.kind) {
    case wire::Answer::Kind::Ignored:
    case wire::Answer::Kind::Challenge: return false;
    case wire::Answer::Kind::VersionMismatch:
      throw ClientRefused("the server speaks protocol version " + std::to_string(a.server_version) + ", this client " +
                          std::to_string(cfg_.protocol_version));
    case wire::Answer::Kind::Refused:
      if (a.code == wire::REFUSAL_BUSY) {
        spdlog::warn("the server is busy ({}); asking again in {} s", a.reason, kBusyRetryS);
        attempt_.retryAt(now + std::int64_t(kBusyRetryS * 1e9));
        return false;
      }
      throw ClientRefused("the server refused the session: " + a.reason);
    case wire::Answer::Kind::Welcome: break;
  }
  session_ = a.session;
  update_period_us_ = a.update_period_us;
  static_world_ = a.static_world;
  if (handoff_) handoff_->watchdog.setStaticWorld(static_world_);  // a server that came back may differ
  if (a.session_key) link_.setKey(*a.session_key);
  link_.setSession(session_);
  const auto& sum = a.scene;
  // The mapping and the scene are set by the first session only: the loop reads them without
  // a lock, so a later session (a server that came back) must not write them.
  if (scene_.name.empty()) {
    mapping_.dim = int(sum.dim());
    mapping_.scale = sum.workspace_scale();
    mapping_.offset = wire::fromWire(sum.workspace_offset());
    mapping_.force_scale = sum.force_scale();
    mapping_.height = sum.lo().z();
    const std::string file = cfg_.scene_file.empty() ? sum.file() : cfg_.scene_file;
    scene_ = kautham::loadAnyScene(file, cfg_.model_dirs);
    if (scene_.topology() != Space::SE2) requireTranslation(scene_, "ariadne-client", true);
    heading_radius_ = scene_.topology() == Space::SE2 ? robotSwing(scene_) : 0.0;
    scene_sha_ = wire::sha256File(file);
    scene_file_ = file;
    if (scene_sha_ != sum.sha256())
      throw InputError(file, 0, "this scene file differs from the server's (" + sum.file() + ")");
  } else if (std::abs(sum.workspace_scale() - mapping_.scale) > 1e-12 * mapping_.scale ||
             (wire::fromWire(sum.workspace_offset()) - mapping_.offset).norm() > 1e-12 || sum.sha256() != scene_sha_) {
    throw ClientRefused("the server that came back serves another scene or mapping (" + sum.name() + ")");
  }
  return true;
}

void ClientLink::connect() {
  if (!transport_->ready(cfg_.handshake_timeout_s * 1000))
    spdlog::warn("no server heard from on {} yet; saying Hello anyway", transport_->describe());
  const auto deadline = monotonicNs() + std::int64_t(cfg_.handshake_timeout_s * 1e9);
  attempt_.begin(monotonicNs());
  for (std::int64_t now = monotonicNs(); now < deadline; now = monotonicNs()) {
    sayHelloIfDue(now);
    if (!transport_->wait(double(std::min(attempt_.nextDue(), deadline) - monotonicNs()) / 1e6)) continue;
    while (const std::size_t n = transport_->receive(rx_))
      if (takeWelcome({rx_.data(), n}, monotonicNs())) {
        last_heard_ = monotonicNs();
        spdlog::info("session {} with {} on {} ({}; {} Hello{}, round trip {:.0f} ms; {} world)", session_,
                     transport_->describe(), scene_.name, wire::methodName(cfg_.method), attempt_.copies(),
                     attempt_.copies() == 1 ? "" : "s", attempt_.rttS() * 1e3, static_world_ ? "static" : "moving");
        return;
      }
  }
  throw std::runtime_error("no answer from " + transport_->describe() + " within " +
                           std::to_string(cfg_.handshake_timeout_s) + " s");
}

void ClientLink::send(wire::Envelope& e, wire::Stream stream) { transport_->send(stream, link_.pack(e)); }

void ClientLink::serve(Handoff& handoff, WorldThread& world, ClientView* view, const guidance::GuidanceGains& gains,
                       const std::atomic<bool>& stop) {
  // Not real-time: the loop never waits on this thread, and a SCHED_FIFO network thread beside
  // the SCHED_FIFO loop tripled the round trip here (110 µs against 37 µs at p50).
  sched_param normal{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  handoff_ = &handoff;
  world_ = &world;
  view_ = view;
  gains_ = gains;
  handoff.watchdog.setStaticWorld(static_world_);
  handoff.watchdog.setRoundTrip(attempt_.rttS());
  assembler_.emplace(scene_.dim, scene_.lo, scene_.hi);
  next_pose_ = monotonicNs();
  last_heard_ = next_pose_;
  const std::int64_t period = std::int64_t(1e9 / cfg_.pose_rate_hz);
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t now = monotonicNs();
    sendRequestsDue(now);
    watchSilence(now);
    if (now >= next_pose_) {
      next_pose_ += period;
      if (next_pose_ < now) next_pose_ = now + period;
      sendPoseIfDue(now);
    }
    if (!transport_->wait(double(next_pose_ - monotonicNs()) / 1e6)) continue;
    // Drain: every datagram waiting is taken now.
    while (const std::size_t n = transport_->receive(rx_)) onDatagram({rx_.data(), n});
  }
}

void ClientLink::sendRequestsDue(std::int64_t now) {
  const std::int64_t start = handoff_->loop_start_ns.load();
  if (start <= 0) return;
  if (next_goal_change_ < cfg_.goal_changes.size() &&
      now - start >= std::int64_t(cfg_.goal_changes[next_goal_change_].at_s * 1e9)) {
    wire::Envelope e;
    wire::toWire(e.mutable_set_goal()->mutable_goal(), cfg_.goal_changes[next_goal_change_].goal);
    send(e);
    spdlog::info("asked for a new goal");
    if (recorder_) {
      const Vec3& g = cfg_.goal_changes[next_goal_change_].goal;
      recorder_->request({{"t_s", double(now - start) * 1e-9}, {"set_goal", {g.x(), g.y(), g.z()}}});
    }
    ++next_goal_change_;
  }
  if (next_obstacle_move_ < cfg_.obstacle_moves.size() &&
      now - start >= std::int64_t(cfg_.obstacle_moves[next_obstacle_move_].at_s * 1e9)) {
    const auto& m = cfg_.obstacle_moves[next_obstacle_move_];
    wire::Envelope e;
    e.mutable_move_obstacle()->set_obstacle(m.obstacle);
    wire::toWire(e.mutable_move_obstacle()->mutable_xyz(), m.xyz);
    e.mutable_move_obstacle()->mutable_rpy();
    send(e);
    spdlog::info("asked to move obstacle {}", m.obstacle);
    if (recorder_)
      recorder_->request({{"t_s", double(now - start) * 1e-9},
                          {"move_obstacle", {{"obstacle", m.obstacle}, {"xyz", {m.xyz.x(), m.xyz.y(), m.xyz.z()}}}}});
    ++next_obstacle_move_;
  }
}

// A new session is sought only after a longer silence than the watchdog's, at least two round
// trips (the first answers to a session's poses take one), and poses keep going meanwhile, so a
// server that was only slow or far is not abandoned: the Hellos name the session, which a server
// that still holds it keeps.
void ClientLink::watchSilence(std::int64_t now) {
  const double rtt = rttS();
  const std::int64_t quiet = std::int64_t(std::max({0.5, 5 * cfg_.watchdog.timeout_s, 2 * rtt}) * 1e9);
  if (!link_down_ && now - last_heard_ > quiet) {
    link_down_ = true;
    attempt_.begin(now, session_);
    spdlog::warn("link lost: guidance fading; saying Hello (backoff {}–{} s)", wire::HelloAttempt::kMinTimeoutS,
                 wire::HelloAttempt::kMaxTimeoutS);
  }
  if (link_down_) sayHelloIfDue(now);
}

// Overdue: later than 1.5 keep-alives after the round trip (a far server's answers come a round
// trip after the poses they answer, which alone must not undo the coding).
bool ClientLink::answerOverdue(std::int64_t now) const noexcept {
  const double rtt = rttS();
  return double(now - last_heard_) * 1e-9 > kOverdueKeepalives * cfg_.pose_coding.keepalive_s + rtt;
}

void ClientLink::sendPoseIfDue(std::int64_t now) {
  handoff_->poses.update();
  const PoseSample& ps = handoff_->poses.front();
  if (!ps.valid) return;
  if (f_.coder.offer(now, ps.t_ns, ps.q, ps.v, ps.cell, answerOverdue(now)) == PoseCoder::Why::Held) return;
  wire::Envelope e;
  auto* p = e.mutable_pose();
  p->set_device_time_ns(now);
  wire::toWire(p->mutable_position(), ps.q);
  wire::toWire(p->mutable_velocity(), ps.v);
  p->set_cell(ps.cell);
  p->set_epoch(have_epoch_);
  p->set_window(have_window_no_);
  p->set_has_window(have_window_);
  if (ps.has_orientation) wire::toWire(p->mutable_orientation(), ps.orientation);
  // Before the first answer, the handshake's round trip: the first windows are sized by it.
  if (f_.answers > 0) p->set_link_rtt_ms(f_.last_rtt_ms);
  else if (attempt_.rttS() > 0) p->set_link_rtt_ms(attempt_.rttS() * 1e3);
  if (f_.poses_sent > 100) p->set_link_quality(f_.quality_now);
  send(e, wire::Stream::Pose);
  ++f_.poses_sent;
  if (f_.poses_sent > 100) {
    int acked = 0;
    for (char a : acked_ring_) acked += a;
    f_.quality_now = acked / 100.0;
    f_.quality_min = std::min(f_.quality_min, f_.quality_now);
  }
  sent_ring_[ring_pos_] = now;
  acked_ring_[ring_pos_] = 0;
  ring_pos_ = (ring_pos_ + 1) % sent_ring_.size();
}

// While the link is down: a Welcome to the attempt opens the new session. False when the
// datagram was not one (perhaps the old session's server was only slow, and answers again).
bool ClientLink::takeReconnect(std::span<const std::uint8_t> d) {
  try {
    if (!takeWelcome(d, monotonicNs())) return false;
  } catch (const ClientRefused& e) {
    spdlog::error("{}", e.what());
    return false;
  }
  link_down_ = false;
  ++f_.reconnects;
  ++f_.session_changes;
  assembler_.emplace(scene_.dim, scene_.lo, scene_.hi);
  have_window_ = false;
  have_epoch_ = have_window_no_ = 0;
  const std::int64_t t = monotonicNs();
  f_.longest_silence_s = std::max(f_.longest_silence_s, double(t - last_heard_) * 1e-9);
  last_heard_ = t;
  handoff_->watchdog.heard(last_heard_);
  spdlog::info("link back: session {}", session_);
  return true;
}

void ClientLink::onDatagram(std::span<const std::uint8_t> d) {
  if (link_down_ && takeReconnect(d)) return;
  wire::Envelope e;
  if (link_.unpack(d, e) != wire::FrameStatus::Ok) return;
  if (link_down_) {
    link_down_ = false;
    spdlog::info("link back: session {} (the same server)", session_);
  }
  const std::int64_t t = monotonicNs();
  handoff_->watchdog.heard(t);
  if (handoff_->loop_start_ns.load() > 0)
    f_.longest_silence_s = std::max(f_.longest_silence_s, double(t - last_heard_) * 1e-9);
  last_heard_ = t;
  if (e.has_heartbeat() && e.heartbeat().device_time_ns() > 0) onAnswer(e.heartbeat().device_time_ns(), t);
  else if (e.has_channel()) onChunk(e.channel());
  else if (e.has_refused()) spdlog::error("server: {}", e.refused().reason());
}

void ClientLink::onAnswer(std::int64_t echo, std::int64_t now) {
  f_.rtt.record(now - echo);
  ++f_.answers;
  f_.last_rtt_ms = double(now - echo) * 1e-6;
  // The watchdog ages the model by half the link's own round trip: the least of the last 32, so
  // that a late answer (queueing, a busy host) is not counted twice, once as silence.
  recent_rtt_ms_[rtt_pos_++ % recent_rtt_ms_.size()] = f_.last_rtt_ms;
  double floor = f_.last_rtt_ms;
  for (std::size_t k = 0; k < std::min<std::size_t>(rtt_pos_, recent_rtt_ms_.size()); ++k)
    floor = std::min(floor, recent_rtt_ms_[k]);
  handoff_->watchdog.setRoundTrip(floor * 1e-3);
  if (view_) view_->linkFigures(f_.last_rtt_ms, f_.quality_now);
  for (std::size_t k = 0; k < sent_ring_.size(); ++k)
    if (sent_ring_[k] == echo) acked_ring_[k] = 1;
}

void ClientLink::onChunk(const wire::ChannelUpdate& chunk) {
  wire::WindowAssembler& a = *assembler_;
  if (a.add(chunk) != wire::WindowAssembler::Result::Complete) return;
  Bundle& b = handoff_->bundles.back();
  std::optional<ViewChannel> shown;
  try {
    installWindow(b, a, cfg_.method, gains_, scene_.dim, session_, heading_radius_);
    // A slice names an SE3 window only: one on any other would rebuild the world for nothing.
    if (scene_.topology() != Space::SE3) b.slice.reset();
    b.serial = ++windows_installed_;
    if (recorder_) {  // before the loop can take it: every tick's window is in the file ahead of it
      std::vector<std::string> chunks;
      for (const auto& c : a.chunks()) chunks.push_back(c.SerializeAsString());
      recorder_->window(b.serial, std::move(chunks));
    }
    // The view's copy is made before the loop can take the bundle, and handed over after it has it.
    if (view_) shown = viewOf(a, b, cfg_.method, scene_.dim);
  } catch (const std::exception& ex) {  // a window the methods cannot take: keep the last one
    spdlog::error("window {} of epoch {} not usable, the last one stays: {}", a.window(), a.epoch(), ex.what());
    return;
  }
  // The world thread builds from the scene as loaded: an SE2 goal in radians, with the cut.
  const Vec3 goal = b.cut ? guidance::headingInRadians(b.goal, heading_radius_) : b.goal;
  const std::optional<double> cut = b.cut;
  const std::optional<Eigen::Quaterniond> slice = b.slice;
  if (slice && (!last_slice_ || last_slice_->angularDistance(*slice) > 1e-9)) {
    ++f_.slices_seen;
    last_slice_ = slice;
  }
  handoff_->bundles.publish();
  if (shown) view_->channel(std::move(*shown));
  ++f_.windows_complete;
  if (a.epoch() != last_epoch_) {
    ++f_.epochs_seen;
    last_epoch_ = a.epoch();
  }
  have_window_ = true;
  have_epoch_ = a.epoch();
  have_window_no_ = a.window();
  try {
    world_->follow(goal, a.movedObstacles(), slice, cut);
  } catch (const std::exception& ex) {  // only bad_alloc or a lock failing: the old world stays
    spdlog::error("could not ask for the operator's re-plan: {}", ex.what());
  }
}

void ClientLink::bye() {
  wire::Envelope e;
  e.mutable_bye();
  send(e);
}

LinkFigures ClientLink::figures() const {
  LinkFigures f = f_;
  f.counters = link_.counters();
  f.transport = transport_->stats();
  return f;
}

}  // namespace ariadne::client
