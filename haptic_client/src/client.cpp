#include "ariadne/haptic/client.h"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>

#include "ariadne.pb.h"
#include "ariadne/proto/convert.h"
#include "ariadne/common/collision.h"
#include "ariadne/common/error.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/ball_guidance.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/path_guidance.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/sim_device.h"
#include "ariadne/haptic/triple_buffer.h"
#include "ariadne/proto/channel_codec.h"
#include "ariadne/proto/link.h"
#include "ariadne/proto/dds_transport.h"
#include "ariadne/proto/impair.h"
#include "ariadne/proto/udp_transport.h"
#include "client_view.h"

namespace ariadne::haptic {

namespace {

using wire::fromWire;
using wire::toWire;

using wire::methodOf;

// One window's guidance, built on the network thread, read by the loop. Never moved: the channel
// method points at the model beside it.
struct Bundle {
  std::uint64_t session = 0, epoch = 0, window = 0;
  guidance::CellModel model;
  std::vector<std::int32_t> ids;  // model id of each local cell
  Vec3 goal = Vec3::Zero();
  guidance::ChannelGuidance channels;
  guidance::BallGuidance balls;
  guidance::PathGuidance path;
  guidance::GuidanceMethod* method = nullptr;
};

struct PoseSample {
  std::int64_t t_ns = 0;
  Vec3 q = Vec3::Zero(), v = Vec3::Zero();
  std::int32_t cell = -1;  // model id
  bool valid = false;
};

// What the person sees and the report checks against: the operator's map and the collision
// model, rebuilt on the world thread when the goal or an obstacle moves.
struct WorldSlot {
  std::unique_ptr<SimulatedOperator> op;
  std::unique_ptr<CollisionChecker> checker;
};

bool sameMoves(const std::vector<wire::MovedObstacle>& a, const std::vector<wire::MovedObstacle>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].index != b[i].index || !a[i].pose.isApprox(b[i].pose, 1e-12)) return false;
  return true;
}

std::int64_t monotonicNs() { return MonotonicClock{}.now(); }

}  // namespace

struct HapticClient::Impl {
  ClientConfig cfg;
  wire::Method method;
  std::unique_ptr<wire::ClientTransport> transport;
  const wire::ClientTransport* raw_transport = nullptr;  // under the impairment, if any
  wire::SecureLink link;
  std::array<std::uint8_t, 65536> rx{};
  // From the handshake.
  Scene scene;
  std::string scene_sha;
  guidance::WorkspaceMapping mapping;
  std::uint64_t session = 0;
  std::uint32_t update_period_us = 4000;
  guidance::GuidanceGains gains;  // scene units
  // Shared with the loop.
  TripleBuffer<Bundle> bundles;
  TripleBuffer<PoseSample> poses;
  TripleBuffer<WorldSlot> worlds;  // produced by the world thread only (after run() made the first)
  std::uint64_t worlds_built = 0;  // world thread; read after it ends
  // The person's re-planning for a new goal or moved obstacles: the network thread asks, the world
  // thread builds the newest request. (On the network thread it took 0.11 s on hole3d, seconds
  // under TSan, and the watchdog faded the guidance at every goal change.)
  struct WorldRequest {
    Vec3 goal;
    std::vector<wire::MovedObstacle> moved;
  };
  std::mutex world_mutex;
  std::condition_variable world_cv;
  std::optional<WorldRequest> world_request;  // the newest not yet taken
  bool world_stop = false;
  LinkWatchdog watchdog;
  std::atomic<std::int64_t> loop_start_ns{0};
  std::atomic<bool> net_stop{false};
  // Network-side figures (read after the network thread ends).
  LatenessHistogram rtt;
  std::uint64_t poses_sent = 0, answers = 0, windows_complete = 0, reconnects = 0, session_changes = 0;
  std::uint64_t epochs_seen = 0;  // model epochs the client received windows of (over all sessions)
  double link_quality_min = 1.0, link_quality_now = 1.0, last_rtt_ms = 0;
  std::atomic<double> longest_silence_s{0};  // the longest gap between valid datagrams
  std::array<std::int64_t, 100> sent_ring{};
  std::array<char, 100> acked_ring{};
  std::size_t ring_pos = 0;
  std::unique_ptr<ClientView> view;  // with --view

  explicit Impl(const ClientConfig& c) : cfg(c), method(methodOf(c.method)) {
    if (!(c.pose_rate_hz > 0 && c.pose_rate_hz <= 1000)) throw std::invalid_argument("pose rate must be in (0, 1000] Hz");
    if (!(c.max_seconds > 0)) throw std::invalid_argument("--seconds must be > 0");
    if (c.transport == "dds") {
      if (c.scene_name.empty()) throw std::invalid_argument("--transport dds needs --scene-name");
      wire::DdsSettings d;
      d.domain = c.dds_domain;
      transport = wire::makeDdsClient(c.scene_name, d);
    } else {
      transport = wire::makeUdpClient(c.host, c.port);
    }
    raw_transport = transport.get();
    if (c.impairment.any()) {
      spdlog::warn("link impaired: {}", c.impairment.describe());
      transport = wire::impair(std::move(transport), c.impairment);
    }
    link.setVersion(c.protocol_version);
    if (c.device != "sim" && c.device != "mouse")
      throw std::invalid_argument("--device: 'sim' or 'mouse' (got '" + c.device + "')");
    if (c.device == "mouse" && c.view.empty())
      throw std::invalid_argument("--device mouse needs --view HOST:PORT: the page's mouse drives the user");
    if (!c.view.empty()) view = std::make_unique<ClientView>(c.view);
  }

  bool waitReadable(double timeout_ms) { return transport->wait(timeout_ms); }
  std::size_t receiveOne() { return transport->receive(rx); }
  void sendEnvelope(wire::SecureLink& l, wire::Envelope& e, wire::Stream stream = wire::Stream::Control) {
    const auto d = l.pack(e);
    transport->send(stream, d);
  }

  // Hello under the pre-shared key; returns the nonce sent.
  std::array<std::uint8_t, wire::kNonceBytes> sendHello(wire::SecureLink& hs) {
    const auto nonce = wire::randomNonce();
    wire::Envelope e;
    auto* h = e.mutable_hello();
    h->set_protocol_version(cfg.protocol_version);
    h->set_method(method);
    h->set_client_name("ariadne-client");
    h->set_client_nonce(std::string(nonce.begin(), nonce.end()));
    DeviceCapabilities caps;
    toWire(h->mutable_caps()->mutable_workspace_lo(), caps.workspace_lo);
    toWire(h->mutable_caps()->mutable_workspace_hi(), caps.workspace_hi);
    h->mutable_caps()->set_max_force(caps.max_force);
    h->mutable_caps()->set_max_stiffness(caps.max_stiffness);
    h->mutable_caps()->set_max_damping(caps.max_damping);
    h->mutable_caps()->set_max_force_rate(caps.max_force_rate);
    sendEnvelope(hs, e);
    return nonce;
  }

  // Takes a Welcome (or throws for a Refused); false for anything else.
  bool takeWelcome(std::span<const std::uint8_t> d, const std::array<std::uint8_t, wire::kNonceBytes>& nonce) {
    wire::SecureLink hs;
    hs.setKey(cfg.key);
    wire::Envelope e;
    const auto st = hs.unpack(d, e, false);
    if (st == wire::FrameStatus::VersionMismatch || (st == wire::FrameStatus::Ok && e.has_welcome() &&
                                                     e.welcome().protocol_version() != cfg.protocol_version))
      throw ClientRefused("the server speaks protocol version " + std::to_string(e.protocol_version()) +
                          ", this client " + std::to_string(cfg.protocol_version));
    if (st != wire::FrameStatus::Ok) return false;
    if (e.has_refused()) throw ClientRefused("the server refused the session: " + e.refused().reason());
    if (!e.has_welcome()) return false;
    const auto& w = e.welcome();
    if (w.client_nonce() != std::string(nonce.begin(), nonce.end())) return false;  // answers an older Hello
    session = w.session_id();
    update_period_us = w.update_period_us();
    if (cfg.key) {
      const std::string& sn = w.server_nonce();
      const std::vector<std::uint8_t> s(sn.begin(), sn.end());
      link.setKey(wire::sessionKey(*cfg.key, nonce, s));
    }
    link.setSession(session);
    const auto& sum = w.scene();
    // The mapping and the scene are set by the first session only: the loop reads them without
    // a lock, so a later session (a server that came back) must not write them.
    if (scene.name.empty()) {
      mapping.dim = int(sum.dim());
      mapping.scale = sum.workspace_scale();
      mapping.offset = fromWire(sum.workspace_offset());
      mapping.force_scale = sum.force_scale();
      mapping.height = sum.lo().z();
    } else if (std::abs(sum.workspace_scale() - mapping.scale) > 1e-12 * mapping.scale ||
               (fromWire(sum.workspace_offset()) - mapping.offset).norm() > 1e-12 || sum.sha256() != scene_sha) {
      throw ClientRefused("the server that came back serves another scene or mapping (" + sum.name() + ")");
    }
    if (scene.name.empty()) {  // first session: the scene the person sees
      const std::string file = cfg.scene_file.empty() ? sum.file() : cfg.scene_file;
      scene = loadScene(file);
      scene_sha = wire::sha256File(file);
      if (scene_sha != sum.sha256())
        throw InputError(file, 0, "this scene file differs from the server's (" + sum.file() + ")");
    }
    return true;
  }

  void connect() {
    if (!transport->ready(cfg.handshake_timeout_s * 1000))
      spdlog::warn("no server heard from on {} yet; saying Hello anyway", transport->describe());
    wire::SecureLink hs;
    hs.setKey(cfg.key);
    hs.setVersion(cfg.protocol_version);
    const auto deadline = monotonicNs() + std::int64_t(cfg.handshake_timeout_s * 1e9);
    while (monotonicNs() < deadline) {
      const auto nonce = sendHello(hs);
      const auto until = monotonicNs() + std::int64_t(cfg.rehello_s * 1e9);
      while (monotonicNs() < until) {
        if (!waitReadable(double(until - monotonicNs()) / 1e6)) break;
        while (const std::size_t n = receiveOne())
          if (takeWelcome({rx.data(), n}, nonce)) {
            watchdog.heard(monotonicNs());
            spdlog::info("session {} with {} on {} ({})", session, transport->describe(), scene.name, cfg.method);
            return;
          }
      }
    }
    throw std::runtime_error("no answer from " + transport->describe() + " within " +
                             std::to_string(cfg.handshake_timeout_s) + " s");
  }

  // --- network thread ---
  // Returns the window's goal.
  Vec3 buildBundle(const wire::WindowAssembler& a) {
    Bundle& b = bundles.back();
    b.ids.clear();
    b.model = a.build(&b.ids);
    b.session = session;
    b.epoch = a.epoch();
    b.window = a.window();
    b.goal = b.model.goal;
    b.method = nullptr;
    if (method == wire::METHOD_CHANNELS) {
      b.channels.install(&b.model, gains);
      b.method = &b.channels;
    } else if (method == wire::METHOD_BALLS) {
      std::vector<Cell> chain;
      std::int32_t c = -1;
      for (std::size_t i = 0; i < b.ids.size(); ++i)
        if (b.ids[i] == a.currentCell()) c = std::int32_t(i);
      for (int k = 0; c >= 0 && k < 4096; c = b.model.nextCell(c), ++k) chain.push_back(b.model.cells[std::size_t(c)]);
      if (!chain.empty()) {
        b.balls.install(chain, b.goal, scene.dim, gains);
        b.method = &b.balls;
      }
    } else if (method == wire::METHOD_PATH) {
      const auto p = a.path();
      if (p.size() >= 2) {
        b.path.install(p, gains);
        b.method = &b.path;
      }
    }
    const Vec3 goal = b.goal;
    // The view's copy is made before the loop can take the bundle, and handed over after it has it.
    std::optional<ViewChannel> shown;
    if (view) shown = showWindow(a, b);
    bundles.publish();
    if (shown) view->channel(std::move(*shown));
    ++windows_complete;
    return goal;
  }

  // Network thread: the window as the view draws it (the bundle is not published yet).
  ViewChannel showWindow(const wire::WindowAssembler& a, const Bundle& b) {
    ViewChannel c;
    c.epoch = b.epoch;
    c.window = b.window;
    c.goal = b.goal;
    c.cells.reserve(b.model.cells.size());
    for (std::size_t i = 0; i < b.model.cells.size(); ++i) {
      const Cell& m = b.model.cells[i];
      ViewCell v;
      v.id = i < b.ids.size() ? b.ids[i] : -1;
      const std::int32_t n = b.model.nextCell(std::int32_t(i));
      v.next = n >= 0 && std::size_t(n) < b.ids.size() ? b.ids[std::size_t(n)] : -1;
      v.centre = m.centre;
      v.size = m.size;
      v.potential = m.potential;
      v.cls = std::uint8_t(m.cls);
      c.cells.push_back(v);
    }
    if (method == wire::METHOD_PATH) c.path = a.path();
    if (method == wire::METHOD_BALLS && b.method == &b.balls) {
      std::int32_t k = -1;
      for (std::size_t i = 0; i < b.ids.size(); ++i)
        if (b.ids[i] == a.currentCell()) k = std::int32_t(i);
      for (int n = 0; k >= 0 && n < 4096; k = b.model.nextCell(k), ++n) {
        const Cell& m = b.model.cells[std::size_t(k)];
        c.balls.emplace_back(m.centre, m.width(scene.dim));
      }
    }
    for (const auto& m : a.movedObstacles()) c.moved.emplace_back(m.index, m.pose);
    return c;
  }

  // Network thread: a new goal or new obstacle poses → the world thread re-plans the person and
  // moves the report's collision model. Never waits for the re-plan; a newer request replaces one
  // not yet started.
  void maybeRebuildWorld(const Vec3& goal, const std::vector<wire::MovedObstacle>& moved, Vec3& worldGoal,
                         std::vector<wire::MovedObstacle>& worldMoved) {
    if ((goal - worldGoal).norm() < 1e-12 && sameMoves(moved, worldMoved)) return;
    if ((goal - worldGoal).norm() >= 1e-12)
      spdlog::info("goal now ({}, {}, {}): the operator re-plans", goal.x(), goal.y(), goal.z());
    if (!sameMoves(moved, worldMoved)) spdlog::info("{} obstacle(s) moved: the operator re-plans", moved.size());
    worldGoal = goal;
    worldMoved = moved;
    {
      std::lock_guard<std::mutex> l(world_mutex);
      world_request = WorldRequest{goal, moved};
    }
    world_cv.notify_one();
  }

  // World thread: builds what the network thread asked for, the newest request first, and hands
  // it to the loop by the triple buffer (the slot it replaces is freed here, not on the loop).
  void worldBuilder() {
    sched_param normal{};  // created by the SCHED_FIFO loop thread: not real-time itself
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
    for (;;) {
      WorldRequest r;
      {
        std::unique_lock<std::mutex> l(world_mutex);
        world_cv.wait(l, [&] { return world_stop || world_request.has_value(); });
        if (world_stop) return;
        r = std::move(*world_request);
        world_request.reset();
      }
      try {
        Scene s = scene;
        s.goal = r.goal;
        for (const auto& m : r.moved)
          if (m.index < s.obstacles.size()) s.obstacles[m.index].pose = m.pose;
        worlds.back().op = std::make_unique<SimulatedOperator>(s, mapping, cfg.op);
        worlds.back().checker = std::make_unique<CollisionChecker>(s);
        worlds.publish();
        ++worlds_built;
      } catch (const std::exception& ex) {
        spdlog::error("the operator could not re-plan: {}", ex.what());
      }
    }
  }

  void network() {
    // Not real-time: the loop never waits on this thread, and a SCHED_FIFO network thread beside
    // the SCHED_FIFO loop tripled the round trip here (110 µs against 37 µs at p50).
    sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
    wire::WindowAssembler assembler(scene.dim, scene.lo, scene.hi);
    const std::int64_t period = std::int64_t(1e9 / cfg.pose_rate_hz);
    std::int64_t nextPose = monotonicNs();
    std::size_t nextGoalChange = 0, nextObstacleMove = 0;
    Vec3 worldGoal = scene.goal;
    std::vector<wire::MovedObstacle> worldMoved;
    bool linkDown = false;
    std::int64_t nextHello = 0;
    std::array<std::uint8_t, wire::kNonceBytes> helloNonce{};
    wire::SecureLink hs;
    hs.setKey(cfg.key);
    hs.setVersion(cfg.protocol_version);
    bool haveWindow = false;
    std::uint64_t haveEpoch = 0, haveWindowNo = 0;
    std::int64_t lastHeard = monotonicNs();
    std::uint64_t lastEpoch = 0;
    // The fade starts at the watchdog's timeout; a new session is sought only after a longer
    // silence, and poses keep going meanwhile, so a server that was only slow is not abandoned.
    const std::int64_t quiet = std::int64_t(std::max(0.5, 5 * cfg.watchdog.timeout_s) * 1e9);
    while (!net_stop.load(std::memory_order_relaxed)) {
      const std::int64_t now = monotonicNs();
      // Requests due.
      const std::int64_t start = loop_start_ns.load();
      if (start > 0 && nextGoalChange < cfg.goal_changes.size() &&
          now - start >= std::int64_t(cfg.goal_changes[nextGoalChange].at_s * 1e9)) {
        wire::Envelope e;
        toWire(e.mutable_set_goal()->mutable_goal(), cfg.goal_changes[nextGoalChange].goal);
        sendEnvelope(link, e);
        spdlog::info("asked for a new goal");
        ++nextGoalChange;
      }
      if (start > 0 && nextObstacleMove < cfg.obstacle_moves.size() &&
          now - start >= std::int64_t(cfg.obstacle_moves[nextObstacleMove].at_s * 1e9)) {
        const auto& m = cfg.obstacle_moves[nextObstacleMove];
        wire::Envelope e;
        e.mutable_move_obstacle()->set_obstacle(m.obstacle);
        toWire(e.mutable_move_obstacle()->mutable_xyz(), m.xyz);
        e.mutable_move_obstacle()->mutable_rpy();
        sendEnvelope(link, e);
        spdlog::info("asked to move obstacle {}", m.obstacle);
        ++nextObstacleMove;
      }
      // The link: quiet for longer than the watchdog's timeout plus a margin → say Hello again.
      if (!linkDown && now - lastHeard > quiet) {
        linkDown = true;
        nextHello = now;
        spdlog::warn("link lost: guidance fading; saying Hello every {} s", cfg.rehello_s);
      }
      if (linkDown && now >= nextHello) {
        helloNonce = sendHello(hs);
        nextHello = now + std::int64_t(cfg.rehello_s * 1e9);
      }
      if (now >= nextPose) {
        nextPose += period;
        if (nextPose < now) nextPose = now + period;
        poses.update();
        const PoseSample& ps = poses.front();
        if (ps.valid) {
          wire::Envelope e;
          auto* p = e.mutable_pose();
          p->set_device_time_ns(now);
          toWire(p->mutable_position(), ps.q);
          toWire(p->mutable_velocity(), ps.v);
          p->set_cell(ps.cell);
          p->set_epoch(haveEpoch);
          p->set_window(haveWindowNo);
          p->set_has_window(haveWindow);
          if (answers > 0) p->set_link_rtt_ms(last_rtt_ms);
          if (poses_sent > 100) p->set_link_quality(link_quality_now);
          sendEnvelope(link, e, wire::Stream::Pose);
          ++poses_sent;
          if (poses_sent > 100) {
            int acked = 0;
            for (char a : acked_ring) acked += a;
            link_quality_now = acked / 100.0;
            link_quality_min = std::min(link_quality_min, link_quality_now);
          }
          sent_ring[ring_pos] = now;
          acked_ring[ring_pos] = 0;
          ring_pos = (ring_pos + 1) % sent_ring.size();
        }
      }
      if (!waitReadable(double(nextPose - monotonicNs()) / 1e6)) continue;
      // Drain: every datagram waiting is taken now.
      while (const std::size_t n = receiveOne()) {
        const std::span<const std::uint8_t> d(rx.data(), n);
        if (linkDown) {
          bool welcomed = false;
          try {
            if ((welcomed = takeWelcome(d, helloNonce))) {
              linkDown = false;
              ++reconnects;
              ++session_changes;
              assembler = wire::WindowAssembler(scene.dim, scene.lo, scene.hi);
              haveWindow = false;
              haveEpoch = haveWindowNo = 0;
              const std::int64_t t = monotonicNs();
              longest_silence_s = std::max(longest_silence_s.load(), double(t - lastHeard) * 1e-9);
              lastHeard = t;
              watchdog.heard(lastHeard);
              spdlog::info("link back: session {}", session);
            }
          } catch (const ClientRefused& e) {
            spdlog::error("{}", e.what());
          }
          if (welcomed) continue;
          // Not a Welcome: perhaps the old session's server was only slow, and answers again.
        }
        wire::Envelope e;
        if (link.unpack(d, e) != wire::FrameStatus::Ok) continue;
        if (linkDown) {
          linkDown = false;
          spdlog::info("link back: session {} (the same server)", session);
        }
        const std::int64_t t = monotonicNs();
        watchdog.heard(t);
        if (loop_start_ns.load() > 0)
          longest_silence_s = std::max(longest_silence_s.load(), double(t - lastHeard) * 1e-9);
        lastHeard = t;
        if (e.has_heartbeat() && e.heartbeat().device_time_ns() > 0) {
          const std::int64_t echo = e.heartbeat().device_time_ns();
          rtt.record(t - echo);
          ++answers;
          last_rtt_ms = double(t - echo) * 1e-6;
          if (view) view->linkFigures(last_rtt_ms, link_quality_now);
          for (std::size_t k = 0; k < sent_ring.size(); ++k)
            if (sent_ring[k] == echo) acked_ring[k] = 1;
        } else if (e.has_channel()) {
          const auto r = assembler.add(e.channel());
          if (r == wire::WindowAssembler::Result::Complete) {
            Vec3 g;
            try {
              g = buildBundle(assembler);
            } catch (const std::exception& ex) {  // a window the methods cannot take: keep the last one
              spdlog::error("window {} of epoch {} not usable, the last one stays: {}", assembler.window(),
                            assembler.epoch(), ex.what());
              continue;
            }
            if (assembler.epoch() != lastEpoch) {
              ++epochs_seen;
              lastEpoch = assembler.epoch();
            }
            haveWindow = true;
            haveEpoch = assembler.epoch();
            haveWindowNo = assembler.window();
            try {
              maybeRebuildWorld(g, assembler.movedObstacles(), worldGoal, worldMoved);
            } catch (const std::exception& ex) {  // only bad_alloc or a lock failing: the old world stays
              spdlog::error("could not ask for the operator's re-plan: {}", ex.what());
            }
          }
        } else if (e.has_refused()) {
          spdlog::error("server: {}", e.refused().reason());
        }
      }
    }
  }

  // --- the loop ---
  nlohmann::json run(const std::atomic<bool>& stop) {
    if (cfg.realtime) spdlog::info("{}", tryRealtime(80).line);
    gains = guidance::gainsInScene(guidance::GuidanceGains{}, mapping);
    SimDeviceParams dp;
    SimulatedDevice device(dp);
    const OperatorParams& opParams = cfg.op;
    device.addMass(opParams.mass);
    device.open();
    device.place(mapping.toDevice(scene.init));
    worlds.back().op = std::make_unique<SimulatedOperator>(scene, mapping, opParams);
    worlds.back().checker = std::make_unique<CollisionChecker>(scene);
    worlds.publish();
    worlds.update();
    SimulatedOperator* op = worlds.front().op.get();
    CollisionChecker* checker = worlds.front().checker.get();
    op->reset(cfg.seed);
    guidance::GuidanceRenderer renderer;
    renderer.configure(dp.caps, gains, 0.5, mapping);
    watchdog.configure(cfg.watchdog);
    const double longest = guidance::sceneExtent(scene.lo, scene.hi, scene.dim);
    const double tol = cfg.goal_tolerance > 0 ? cfg.goal_tolerance : 0.01 * longest;
    const bool mouse = cfg.device == "mouse";
    if (view) view->start(scene, mapping, cfg.method, cfg.device, dp.caps.max_force, cfg.watchdog.timeout_s);
    Vec3 mouseQ = scene.init, mouseP = mapping.toDevice(scene.init), mouseV = Vec3::Zero();
    std::uint64_t mouseTick = 0;  // when the last position came

    Bundle* bundle = nullptr;
    std::uint64_t bundles_taken = 0;
    int collisions = 0;
    bool inContact = false, completed = false;
    double freeFor = 0, completedAt = 0, peak = 0, minGain = 1;
    double lastGain = 1, maxReturnStep = 0;  // the largest tick-to-tick force change while guidance returns
    Vec3 lastF = Vec3::Zero();
    std::uint64_t outOfWindow = 0, guidedTicks = 0;  // ticks the user was outside the cached cells
    Vec3 goal = scene.goal;
    MonotonicClock clock;
    LoopStats stats;
    loop_start_ns = clock.now();
    watchdog.heard(loop_start_ns);  // setup took time; the link was fine at the handshake
    std::thread world([this] { worldBuilder(); });
    // Stops and joins the world thread however run() leaves (a thread that cannot start throws).
    struct WorldStop {
      Impl& I;
      std::thread& t;
      void operator()() {
        if (!t.joinable()) return;
        {
          std::lock_guard<std::mutex> l(I.world_mutex);
          I.world_stop = true;
        }
        I.world_cv.notify_one();
        t.join();  // a re-plan under way is finished first
      }
      ~WorldStop() { (*this)(); }
    } stopWorld{*this, world};
    std::uint64_t worldsTaken = 0;
    std::thread net([this] { network(); });
    // The loop body: real-time safe. Takes the newest window and operator by pointer swaps,
    // renders, fades with the watchdog, commands the device, publishes the pose (and, every 16th
    // tick, the view's sample: a triple-buffer slot, no allocation, no lock). With the mouse, the
    // position is the page's and the force is only shown.
    auto body = [&](std::uint64_t tick, double t, double dt) {
      if (bundles.update()) {
        bundle = &bundles.front();
        renderer.replace(method == wire::METHOD_NONE ? nullptr : bundle->method);
        goal = bundle->goal;
        ++bundles_taken;
      }
      Vec3 p, v;
      if (mouse) {
        // The page sends at most 60 positions a second: the velocity is the step over the time
        // since the last one (held between them), and drops to zero when the mouse rests.
        if (view->takeMouse(mouseQ)) {
          const Vec3 np = mapping.toDevice(mouseQ);
          const double since = double(std::max<std::uint64_t>(1, tick - mouseTick)) * dt;
          mouseV = since < 0.1 ? Vec3((np - mouseP) / since) : Vec3::Zero();
          mouseP = np;
          mouseTick = tick;
        } else if (double(tick - mouseTick) * dt > 0.1) {
          mouseV.setZero();
        }
        p = mouseP;
        v = mouseV.allFinite() ? mouseV : Vec3::Zero();
      } else {
        device.position(p);
        device.velocity(v);
      }
      if (worlds.update()) {
        op = worlds.front().op.get();
        checker = worlds.front().checker.get();
        op->resume(p, cfg.seed + bundles_taken);
        ++worldsTaken;
      }
      const Vec3 q = mapping.toScene(p), vq = mapping.velocityToScene(v);
      const double gain = watchdog.update(clock.now(), dt);
      minGain = std::min(minGain, gain);
      // Method none renders nothing, so a quiet link has nothing to fade and adds no damping.
      const double damping = method == wire::METHOD_NONE ? 0.0 : watchdog.damping();
      Vec3 f = mapping.forceToDevice(renderer.render(q, vq, dt)) * gain - damping * v;
      if (!f.allFinite()) f.setZero();
      const double n = f.norm();
      if (n > dp.caps.max_force) f *= dp.caps.max_force / n;
      if (!mouse) device.setForce(f);
      peak = std::max(peak, mouse ? f.norm() : device.motorForce().norm());
      if (gain > lastGain && gain < 1) maxReturnStep = std::max(maxReturnStep, (f - lastF).norm());
      lastGain = gain;
      lastF = f;
      if (bundle && method == wire::METHOD_CHANNELS) {
        ++guidedTicks;
        outOfWindow += renderer.lastTick().state == guidance::GuidanceState::OutOfModel;
      }
      // The pose for the network thread.
      PoseSample& ps = poses.back();
      ps.t_ns = clock.now();
      ps.q = q;
      ps.v = vq;
      const std::int32_t local = (bundle && method == wire::METHOD_CHANNELS) ? bundle->channels.currentCell() : -1;
      ps.cell = (local >= 0 && std::size_t(local) < bundle->ids.size()) ? bundle->ids[std::size_t(local)] : -1;
      ps.valid = true;
      poses.publish();
      // The simulated hand, and the collision check of the report.
      const bool colliding = checker->inCollision(q);
      if (colliding) {
        if (!inContact) ++collisions;
        inContact = true;
        freeFor = 0;
      } else if (inContact && (freeFor += dt) >= 0.05) {
        inContact = false;
      }
      if (!mouse) {
        device.setHandForce(op->handForce(dt, p, v, device.motorForce(), colliding));
        device.step(dt);
      }
      if (view && (tick % 16 == 0)) {
        ViewSample& vs = view->sample();
        const guidance::GuidanceTick& gt = renderer.lastTick();
        vs.tick = tick;
        vs.t_s = t;
        vs.q = q;
        vs.force = f;
        vs.gain = gain;
        vs.link_up = watchdog.linkUp();
        vs.state = std::uint8_t(gt.state);
        vs.cell = gt.cell;
        vs.next = gt.next;
        vs.local_path_count = 0;
        if (bundle && method == wire::METHOD_CHANNELS) {
          const auto toId = [&](std::int32_t c) {
            return c >= 0 && std::size_t(c) < bundle->ids.size() ? bundle->ids[std::size_t(c)] : -1;
          };
          vs.cell = toId(bundle->channels.currentCell());
          vs.next = toId(bundle->channels.nextCell());
          const auto& lp = bundle->channels.localPath();
          vs.local_path_count = std::min<int>(lp.count, int(vs.local_path.size()));
          for (int k = 0; k < vs.local_path_count; ++k) vs.local_path[std::size_t(k)] = lp.points[std::size_t(k)];
        }
        vs.epoch = bundle ? bundle->epoch : 0;
        vs.window = bundle ? bundle->window : 0;
        vs.collisions = collisions;
        vs.completed = completed;
        vs.valid = true;
        view->publish();
      }
      if (!completed && guidance::sceneNorm(q - goal, scene.dim) <= tol) {
        completed = true;
        completedAt = t;
        if (cfg.until_goal) return TickResult::Stop;
      }
      return TickResult::Continue;
    };
    const auto result =
        runDeadlineLoop(clock, 1000000, std::uint64_t(cfg.max_seconds * 1000), body, stats, &stop);
    net_stop = true;
    net.join();
    stopWorld();  // the network thread asks no more; worlds_built is read below
    if (view) view->stop();
    wire::Envelope bye;
    bye.mutable_bye();
    sendEnvelope(link, bye);
    Vec3 end;
    device.position(end);
    if (mouse) end = mapping.toDevice(mouseQ);
    nlohmann::json j;
    j["completed"] = completed;
    j["collisions"] = collisions;
    j["time_s"] = completed ? completedAt : double(stats.ticks) * 1e-3;
    j["loop"] = {{"ticks", stats.ticks},
                 {"overruns", stats.overruns},
                 {"lateness_p99_us", stats.lateness.percentileUs(0.99)},
                 {"lateness_max_us", stats.lateness.maxUs()},
                 {"out_of_window_ticks", outOfWindow},
                 {"guided_ticks", guidedTicks},
                 {"ended", toString(result)}};
    j["link"] = {{"rtt_p50_us", rtt.percentileUs(0.5)},
                 {"rtt_p99_us", rtt.percentileUs(0.99)},
                 {"received", link.counters().received},
                 {"lost", poses_sent >= answers ? poses_sent - answers : 0},
                 {"poses_sent", poses_sent},
                 {"dropped", link.counters().dropped()},
                 {"quality_min", link_quality_min},
                 {"longest_silence_s", longest_silence_s.load()},
                 {"reconnects", reconnects},
                 {"transport", cfg.transport},
                 {"deadline_misses", wire::ddsDeadlineMisses(*raw_transport)}};
    j["channel_updates"] = windows_complete;
    j["model_epochs"] = epochs_seen;
    j["world_updates"] = worldsTaken;  // re-planned worlds the loop took (goal or obstacle changes followed)
    j["worlds_built"] = worlds_built;  // re-plans finished, also one that ended after the loop
    j["watchdog"] = {{"fades", watchdog.fades()},
                     {"longest_fade_s", watchdog.longestFade()},
                     {"silence_to_zero_s", watchdog.longestSilenceToZero()},
                     {"max_return_step_n", maxReturnStep},
                     {"min_gain", minGain}};
    const auto ic = wire::impairCounters(*transport);
    j["link"]["impairment"] = {{"applied", cfg.impairment.describe()},
                               {"passed", ic.passed},
                               {"lost", ic.lost},
                               {"outage_lost", ic.outage_lost},
                               {"duplicated", ic.duplicated},
                               {"reordered", ic.reordered},
                               {"corrupted", ic.corrupted}};
    j["peak_force_n"] = peak;
    j["goal"] = {goal.x(), goal.y(), goal.z()};
    const Vec3 qe = mapping.toScene(end);
    j["end"] = {qe.x(), qe.y(), qe.z()};
    j["method"] = cfg.method;
    j["scene"] = scene.name;
    j["device"] = cfg.device;
    if (view) j["view"] = view->report();
    return j;
  }
};

HapticClient::HapticClient(const ClientConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
HapticClient::~HapticClient() = default;
void HapticClient::connect() { impl_->connect(); }
std::string HapticClient::viewUrl() const { return impl_->view ? impl_->view->url() : std::string(); }
nlohmann::json HapticClient::run(const std::atomic<bool>& stop) { return impl_->run(stop); }

}  // namespace ariadne::haptic
