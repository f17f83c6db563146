#include "ariadne/server/server.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "ariadne.pb.h"
#include "ariadne/proto/convert.h"
#include "ariadne/common/error.h"
#include "ariadne/common/yaml_numbers.h"
#include "ariadne/guidance/cell_model.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/roadmap.h"
#include "ariadne/proto/channel_codec.h"
#include "ariadne/proto/link.h"
#include "ariadne/proto/dds_transport.h"
#include "ariadne/proto/impair.h"
#include "ariadne/proto/udp_transport.h"
#include "ariadne/view/view_server.h"

namespace ariadne::server {

using Clock = std::chrono::steady_clock;

// --- configuration ---

ServerConfig ServerConfig::load(const std::string& path, ServerConfig c) {
  forEachYamlNumber(path, "server configuration", [&](const std::string& field, int line, double v) {
    auto number = [&](double lo, double hi) {
      if (!(v >= lo && v <= hi))
        throw InputError(path, line, field + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                                         std::to_string(hi) + "]");
      return v;
    };
    if (field == "window_ahead") c.window_ahead = int(number(1, 4096));
    else if (field == "window_refresh") c.window_refresh = int(number(1, 4096));
    else if (field == "resend_ms") c.resend_ms = number(1, 60000);
    else if (field == "session_timeout_s") c.session_timeout_s = number(0.1, 86400);
    else if (field == "max_sessions") c.max_sessions = int(number(1, 100000));
    else if (field == "update_period_us") c.update_period_us = std::uint32_t(number(100, 1e7));
    else throw InputError(path, line, "unknown setting '" + field + "'");
  });
  if (c.window_refresh > c.window_ahead) throw InputError(path, 0, "window_refresh must not exceed window_ahead");
  return c;
}

namespace {

using wire::fromWire;
using wire::toWire;

// One plan's published state: shared by every session with the same goal and method needs, so
// that N sessions on one goal plan once and hold one model. Immutable once published.
struct PlanData {
  guidance::CellModel model;
  std::vector<Eigen::Vector3d> path;  // method 1
  std::vector<wire::MovedObstacle> moved;  // obstacles away from where the scene file has them
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  bool solved = false;
  std::string message;
};

// At most `bytes` of s, cut before a UTF-8 continuation byte so that no character is split.
std::string utf8Prefix(const std::string& s, std::size_t bytes) {
  if (s.size() <= bytes) return s;
  std::size_t n = bytes;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}

// What one session reads now: its plan's data and its own epoch, which grows by one with every
// change the session sees (a new plan, the same plan republished), so that it never goes back.
struct Snapshot {
  std::shared_ptr<const PlanData> plan;
  std::uint64_t epoch = 0;
  explicit operator bool() const noexcept { return plan != nullptr; }
  const PlanData* operator->() const noexcept { return plan.get(); }
};

// A planner and the sessions that share it (the worker's).
struct Plan {
  std::unique_ptr<planner::KauthamPlanner> planner;
  bool with_path = false;  // method 1's path is planned too
  std::set<std::uint64_t> sessions;
  std::shared_ptr<const PlanData> data;
};

struct Job {
  enum Kind { Open, Goal, Obstacle, Method, Close } kind;
  std::uint64_t session = 0;
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::size_t obstacle = 0;
  wire::Method method = wire::METHOD_CHANNELS;
};

struct Session {
  std::uint64_t id = 0;
  wire::PeerId peer = 0;
  wire::SecureLink link;
  wire::Method method = wire::METHOD_CHANNELS;
  Clock::time_point last_heard;
  std::int32_t cell = -1;
  // The window last sent.
  std::uint64_t window_epoch = 0, window_no = 0;
  bool window_sent = false;
  std::vector<std::int32_t> chain;
  std::vector<std::int32_t> ids;
  Clock::time_point window_at;
  std::uint64_t windows = 0;
  // For the overview page.
  std::string client_name, address;
  Clock::time_point opened_at;
  std::uint64_t poses = 0;
  std::optional<double> rtt_ms, link_quality;  // as the client reports them
};

}  // namespace

struct PlanningServer::Impl {
  Scene scene;
  std::string scene_file, scene_sha;
  ServerConfig cfg;
  std::unique_ptr<wire::ServerTransport> transport;
  std::uint16_t udp_port = 0;
  wire::SecureLink handshake;  // pre-shared key, no replay window: Hello, Welcome, Refused
  std::map<std::uint64_t, Session> sessions;
  std::map<wire::PeerId, std::uint64_t> by_peer;
  std::set<std::string> recent_nonces;
  std::uint64_t next_id = 1;
  ServerTotals totals;
  mutable std::mutex totals_mutex;

  // Worker side.
  std::mutex jobs_mutex;
  std::condition_variable jobs_cv;
  std::deque<Job> jobs;
  bool stopping = false;
  std::mutex snap_mutex;
  std::map<std::uint64_t, Snapshot> snapshots;

  std::vector<Eigen::Isometry3d> original_poses;  // as the scene file has them

  // The overview page: the network thread writes the sessions' summary while a page has asked
  // for it in the last few seconds, the view thread serves it. The view is declared after what its
  // document reads, so that it stops first.
  std::mutex overview_mutex;
  std::string overview_json;
  std::atomic<std::int64_t> overview_asked_ns{0};
  std::unique_ptr<view::ViewServer> view;

  Impl(const Scene& s, const std::string& file, const ServerConfig& c) : scene(s), scene_file(file), cfg(c) {
    for (const auto& o : s.obstacles) original_poses.push_back(o.pose);
    scene_sha = wire::sha256File(file);
    handshake.setKey(cfg.key);
    if (cfg.transport == "dds") {
      wire::DdsSettings d;
      d.domain = cfg.dds_domain;
      transport = wire::makeDdsServer(scene.name, d);
    } else {
      transport = wire::makeUdpServer(cfg.host, cfg.port);
      udp_port = wire::udpPort(*transport);
    }
    if (cfg.impairment.any()) {
      spdlog::warn("link impaired: {}", cfg.impairment.describe());
      transport = wire::impair(std::move(transport), cfg.impairment);
    }
    if (!cfg.view.empty()) {
      view = std::make_unique<view::ViewServer>(cfg.view);
      view->page("/server.html", "server.html");
      view->page("/view.css", "view.css");
      view->document("/sessions.json", [this] {
        overview_asked_ns = Clock::now().time_since_epoch().count();
        std::lock_guard<std::mutex> l(overview_mutex);
        return overview_json;
      });
      summarize();
    }
  }

  // Network thread, every housekeeping round: the overview, while somebody looks at it.
  void maybeSummarize() {
    const auto asked = Clock::time_point(Clock::duration(overview_asked_ns.load()));
    if (Clock::now() - asked > std::chrono::seconds(5)) return;
    try {
      summarize();
    } catch (const std::exception& e) {  // the overview is an aid: it never stops the server
      spdlog::warn("overview not updated: {}", e.what());
    }
  }

  // Network thread: what the overview page shows, every housekeeping round.
  void summarize() {
    nlohmann::json j;
    j["scene"] = scene.name;
    j["transport"] = cfg.transport;
    j["where"] = transport->describe();
    j["max_sessions"] = cfg.max_sessions;
    {
      std::lock_guard<std::mutex> l(totals_mutex);
      j["totals"] = {{"sessions", totals.sessions}, {"poses", totals.poses},     {"windows", totals.windows},
                     {"refused", totals.refused},   {"forged", totals.forged},   {"replayed", totals.replayed},
                     {"malformed", totals.malformed}};
    }
    const auto now = Clock::now();
    nlohmann::json list = nlohmann::json::array();
    for (const auto& [id, s] : sessions) {
      const auto snap = snapshot(id);
      list.push_back({{"session", id},
                      {"client", s.client_name},
                      {"address", s.address},
                      {"scene", scene.name},
                      {"method", wire::methodName(s.method)},
                      {"link_quality", s.link_quality ? nlohmann::json(*s.link_quality) : nlohmann::json(nullptr)},
                      {"rtt_ms", s.rtt_ms ? nlohmann::json(*s.rtt_ms) : nlohmann::json(nullptr)},
                      {"poses", s.poses},
                      {"windows", s.windows},
                      {"epoch", snap.epoch},
                      {"cell", s.cell},
                      {"last_heard_s", std::chrono::duration<double>(now - s.last_heard).count()},
                      {"open_s", std::chrono::duration<double>(now - s.opened_at).count()}});
    }
    j["sessions"] = std::move(list);
    // A client names itself: bytes that are not UTF-8 become U+FFFD rather than an exception.
    std::string out = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    std::lock_guard<std::mutex> l(overview_mutex);
    overview_json = std::move(out);
  }

  // Queues a job for the worker. Sessions open and close always; requests beyond kMaxJobs
  // waiting are dropped, so a flood of requests cannot grow the queue without bound.
  static constexpr std::size_t kMaxJobs = 256;
  void post(Job j) {
    {
      std::lock_guard<std::mutex> l(jobs_mutex);
      if (jobs.size() >= kMaxJobs && j.kind != Job::Open && j.kind != Job::Close) {
        spdlog::warn("session {}: request dropped, {} jobs already waiting", j.session, jobs.size());
        return;
      }
      jobs.push_back(std::move(j));
    }
    jobs_cv.notify_one();
  }

  Snapshot snapshot(std::uint64_t id) {
    std::lock_guard<std::mutex> l(snap_mutex);
    auto it = snapshots.find(id);
    return it == snapshots.end() ? Snapshot{} : it->second;
  }

  // --- worker: plans off the network thread and publishes snapshots ---
  // Sessions that want the same goal (and the same need for method 1's path) share one plan.
  std::map<std::uint64_t, Plan> plans;            // worker only
  std::map<std::uint64_t, std::uint64_t> plan_of;  // session → plan, worker only
  std::uint64_t next_plan = 1;

  // Plans the published state of `pl` and hands it to every session of the plan.
  void publish(Plan& pl) {
    auto& P = *pl.planner;
    auto d = std::make_shared<PlanData>();
    d->solved = P.status() == planner::PlanStatus::Solved;
    d->message = P.message();
    d->goal = P.goal();
    for (std::size_t i = 0; i < scene.obstacles.size(); ++i)
      if (!scene.obstacles[i].pose.isApprox(original_poses[i], 1e-12))
        d->moved.push_back({std::uint32_t(i), scene.obstacles[i].pose});
    if (d->solved) {
      d->model = planner::makeCellModel(P);
      if (pl.with_path) d->path = planner::clearSolutionPath(P.scene(), P.init(), P.goal(), 0.5, 5.0);
    }
    pl.data = std::move(d);
    std::lock_guard<std::mutex> l(snap_mutex);
    for (std::uint64_t s : pl.sessions) {
      auto& view = snapshots[s];
      view = Snapshot{pl.data, view.epoch + 1};
    }
  }

  void leave(std::uint64_t session) {
    auto it = plan_of.find(session);
    if (it == plan_of.end()) return;
    auto p = plans.find(it->second);
    plan_of.erase(it);
    if (p == plans.end()) return;
    p->second.sessions.erase(session);
    if (p->second.sessions.empty()) plans.erase(p);
  }

  // Moves `session` to the plan for (goal, with_path): an existing one, or a new one planned now.
  void join(std::uint64_t session, const Eigen::Vector3d& goal, bool with_path) {
    leave(session);
    for (auto& [id, pl] : plans) {
      if (pl.with_path != with_path || (pl.planner->goal() - goal).norm() > 1e-12) continue;
      pl.sessions.insert(session);
      plan_of[session] = id;
      std::lock_guard<std::mutex> l(snap_mutex);
      auto& view = snapshots[session];
      view = Snapshot{pl.data, view.epoch + 1};
      return;
    }
    Plan pl;
    pl.planner = std::make_unique<planner::KauthamPlanner>(scene, 1);
    pl.planner->solve();
    if ((pl.planner->goal() - goal).norm() > 1e-12) pl.planner->setGoal(goal);
    pl.with_path = with_path;
    pl.sessions.insert(session);
    const std::uint64_t id = next_plan++;
    plan_of[session] = id;
    publish(plans.emplace(id, std::move(pl)).first->second);
  }

  void worker() {
    static const bool seeded = (planner::RoadmapPlanner::seed(1), true);
    (void)seeded;
    for (;;) {
      Job j;
      {
        std::unique_lock<std::mutex> l(jobs_mutex);
        jobs_cv.wait(l, [&] { return stopping || !jobs.empty(); });
        if (stopping) return;
        j = std::move(jobs.front());
        jobs.pop_front();
      }
      const auto t0 = Clock::now();
      try {
        runJob(j);
      } catch (const std::exception& ex) {  // a request the planner cannot take must not stop the server
        spdlog::error("worker: job {} for session {} failed: {}", int(j.kind), j.session, ex.what());
      }
      spdlog::debug("worker: job {} for session {} in {:.1f} ms ({} plans)", int(j.kind), j.session,
                    std::chrono::duration<double, std::milli>(Clock::now() - t0).count(), plans.size());
    }
  }

  void runJob(const Job& j) {
    const auto current = [&]() -> Plan* {
      auto it = plan_of.find(j.session);
      return it == plan_of.end() ? nullptr : &plans.at(it->second);
    };
    switch (j.kind) {
      case Job::Open: join(j.session, scene.goal, j.method == wire::METHOD_PATH); break;
      case Job::Goal:
        if (Plan* pl = current()) {
          if (pl->sessions.size() == 1 && std::none_of(plans.begin(), plans.end(), [&](const auto& kv) {
                return kv.second.with_path == pl->with_path && (kv.second.planner->goal() - j.v).norm() <= 1e-12;
              })) {
            pl->planner->setGoal(j.v);  // its own plan: one triangular solve re-targets it
            publish(*pl);
          } else {
            join(j.session, j.v, pl->with_path);
          }
        }
        break;
      case Job::Method:
        if (Plan* pl = current()) {
          const bool with_path = j.method == wire::METHOD_PATH;
          if (with_path != pl->with_path) {
            join(j.session, pl->planner->goal(), with_path);
          } else {  // the same plan: a new epoch, so the session gets a fresh window for its method
            std::lock_guard<std::mutex> l(snap_mutex);
            auto& view = snapshots[j.session];
            view = Snapshot{pl->data, view.epoch + 1};
          }
        }
        break;
      case Job::Obstacle:  // one world: every plan changes
        scene.obstacles.at(j.obstacle).pose = j.pose;
        for (auto& [id, pl] : plans) {
          pl.planner->moveObstacle(j.obstacle, j.pose);
          publish(pl);
        }
        break;
      case Job::Close:
        leave(j.session);
        {
          std::lock_guard<std::mutex> l(snap_mutex);
          snapshots.erase(j.session);
        }
        break;
    }
  }

  // --- network thread ---
  void send(Session& s, wire::Envelope& e, wire::Stream stream) {
    const auto d = s.link.pack(e);
    transport->send(s.peer, stream, d);
    std::lock_guard<std::mutex> l(totals_mutex);
    ++totals.datagrams_out;
  }

  void refuse(wire::PeerId to, const std::string& reason) {
    wire::Envelope e;
    e.mutable_refused()->set_reason(reason);
    e.mutable_refused()->set_protocol_version(wire::kProtocolVersion);
    const auto d = handshake.pack(e);
    transport->send(to, wire::Stream::Control, d);
    std::lock_guard<std::mutex> l(totals_mutex);
    ++totals.refused;
  }

  void count(wire::FrameStatus st) {
    std::lock_guard<std::mutex> l(totals_mutex);
    switch (st) {
      case wire::FrameStatus::Forged:
      case wire::FrameStatus::TooShort: ++totals.forged; break;
      case wire::FrameStatus::Replayed: ++totals.replayed; break;
      case wire::FrameStatus::Malformed:
      case wire::FrameStatus::VersionMismatch: ++totals.malformed; break;
      case wire::FrameStatus::Oversized: ++totals.oversized; break;
      case wire::FrameStatus::Ok: break;
    }
  }

  void onHello(const wire::Envelope& e, wire::PeerId peer) {
    const auto& h = e.hello();
    if (h.protocol_version() != wire::kProtocolVersion) {
      spdlog::warn("refused {}: protocol version {}, this server speaks {}", transport->peerName(peer),
                   h.protocol_version(), wire::kProtocolVersion);
      refuse(peer, "protocol version " + std::to_string(h.protocol_version()) + " is not this server's version " +
                       std::to_string(wire::kProtocolVersion));
      return;
    }
    if (h.client_nonce().size() != wire::kNonceBytes) {
      refuse(peer, "hello without a 16-byte nonce");
      return;
    }
    if (!recent_nonces.insert(h.client_nonce()).second) {  // a replayed hello opens nothing
      std::lock_guard<std::mutex> l(totals_mutex);
      ++totals.replayed;
      return;
    }
    // The mapping fits the scene into this client's device.
    guidance::DeviceCapabilities caps;
    caps.workspace_lo = fromWire(h.caps().workspace_lo());
    caps.workspace_hi = fromWire(h.caps().workspace_hi());
    caps.max_force = h.caps().max_force();
    guidance::WorkspaceMapping mapping;
    try {
      mapping = guidance::WorkspaceMapping::fit(scene.lo, scene.hi, scene.dim, caps);
    } catch (const std::invalid_argument& ex) {
      refuse(peer, std::string("device capabilities: ") + ex.what());
      return;
    }
    if (auto old = by_peer.find(peer); old != by_peer.end()) closeSession(old->second, "reopened");
    if (int(sessions.size()) >= cfg.max_sessions) {
      refuse(peer, "server full (" + std::to_string(cfg.max_sessions) + " sessions)");
      return;
    }
    {
      std::lock_guard<std::mutex> l(jobs_mutex);
      if (jobs.size() >= kMaxJobs) {  // planning is behind: say so rather than queue without bound
        refuse(peer, "server busy, try again");
        return;
      }
    }
    Session s;
    s.id = next_id++;
    s.peer = peer;
    s.method = h.method();
    s.last_heard = Clock::now();
    s.opened_at = s.last_heard;
    s.client_name = utf8Prefix(h.client_name(), 64);
    s.address = transport->peerName(peer);
    const auto server_nonce = wire::randomNonce();
    if (cfg.key) {
      const std::vector<std::uint8_t> cn(h.client_nonce().begin(), h.client_nonce().end());
      s.link.setKey(wire::sessionKey(*cfg.key, cn, server_nonce));
    }
    s.link.setSession(s.id);
    wire::Envelope w;
    auto* wel = w.mutable_welcome();
    wel->set_protocol_version(wire::kProtocolVersion);
    wel->set_session_id(s.id);
    wel->set_server_nonce(std::string(server_nonce.begin(), server_nonce.end()));
    wel->set_client_nonce(h.client_nonce());
    wel->set_method(s.method);
    wel->set_update_period_us(cfg.update_period_us);
    auto* sum = wel->mutable_scene();
    sum->set_name(scene.name);
    sum->set_dim(std::uint32_t(scene.dim));
    toWire(sum->mutable_lo(), scene.lo);
    toWire(sum->mutable_hi(), scene.hi);
    toWire(sum->mutable_init(), scene.init);
    toWire(sum->mutable_goal(), scene.goal);
    sum->set_workspace_scale(mapping.scale);
    toWire(sum->mutable_workspace_offset(), mapping.offset);
    sum->set_force_scale(mapping.force_scale);
    sum->set_file(scene_file);
    sum->set_sha256(scene_sha);
    sum->set_obstacles(std::uint32_t(scene.obstacles.size()));
    const auto d = handshake.pack(w);
    transport->send(peer, wire::Stream::Control, d);
    spdlog::info("session {} opened for {} ({}, method {})", s.id, transport->peerName(peer), h.client_name(),
                 wire::Method_Name(s.method));
    by_peer[peer] = s.id;
    post(Job{Job::Open, s.id, {}, {}, 0, s.method});
    sessions.emplace(s.id, std::move(s));
    std::lock_guard<std::mutex> l(totals_mutex);
    ++totals.sessions;
  }

  void closeSession(std::uint64_t id, const char* why) {
    auto it = sessions.find(id);
    if (it == sessions.end()) return;
    spdlog::info("session {} closed: {}", id, why);
    by_peer.erase(it->second.peer);
    transport->forget(it->second.peer);
    sessions.erase(it);
    post(Job{Job::Close, id});
  }

  // The cells ahead of the user along the descent, with every neighbour of them.
  void makeWindow(Session& s, const Snapshot& snap, std::int32_t cur) {
    s.chain.clear();
    std::set<std::int32_t> ids;
    const auto& model = snap->model;
    for (std::int32_t c = cur, k = 0; c >= 0 && k <= cfg.window_ahead; c = model.nextCell(c), ++k) {
      s.chain.push_back(c);
      ids.insert(c);
      for (std::int32_t j : model.neighbours(c)) ids.insert(j);
      if (c == model.goal_cell) break;
    }
    s.ids.assign(ids.begin(), ids.end());
    s.window_no = s.window_epoch == snap.epoch && s.window_sent ? s.window_no + 1 : 0;
    s.window_epoch = snap.epoch;
    s.window_sent = true;
  }

  void sendWindow(Session& s, const Snapshot& snap, std::int32_t cur, std::int64_t echo) {
    auto chunks = wire::encodeWindow(snap->model, s.ids, wire::WindowInfo{s.id, s.window_epoch, s.window_no, cur},
                                     s.method == wire::METHOD_PATH ? std::span<const Eigen::Vector3d>(snap->path)
                                                                   : std::span<const Eigen::Vector3d>(),
                                     snap->moved);
    for (auto& e : chunks) {
      e.mutable_channel()->set_echo_device_time_ns(echo);
      send(s, e, wire::Stream::Channel);
    }
    s.window_at = Clock::now();
    ++s.windows;
    std::lock_guard<std::mutex> l(totals_mutex);
    ++totals.windows;
  }

  void onPose(Session& s, const wire::Pose& p) {
    {
      std::lock_guard<std::mutex> l(totals_mutex);
      ++totals.poses;
    }
    ++s.poses;
    if (p.has_link_rtt_ms() && std::isfinite(p.link_rtt_ms()) && p.link_rtt_ms() >= 0) s.rtt_ms = p.link_rtt_ms();
    if (p.has_link_quality() && p.link_quality() >= 0 && p.link_quality() <= 1) s.link_quality = p.link_quality();
    const auto snap = snapshot(s.id);
    wire::Envelope hb;
    hb.mutable_heartbeat()->set_device_time_ns(p.device_time_ns());
    hb.mutable_heartbeat()->set_epoch(snap.epoch);
    send(s, hb, wire::Stream::Pose);  // the answer first: the round trip is timed from it
    if (!snap || !snap->solved) return;
    const Eigen::Vector3d q = fromWire(p.position());
    const std::int32_t hint = p.cell() >= 0 && std::size_t(p.cell()) < snap->model.size() ? p.cell() : s.cell;
    const std::int32_t cur = snap->model.locate(q, hint);
    if (cur < 0) return;
    s.cell = cur;
    const bool newEpoch = !s.window_sent || s.window_epoch != snap.epoch;
    bool advanced = false;
    if (!newEpoch) {
      const auto it = std::find(s.chain.begin(), s.chain.end(), cur);
      advanced = it == s.chain.end() || int(it - s.chain.begin()) >= cfg.window_refresh;
    }
    if (newEpoch || advanced) {
      makeWindow(s, snap, cur);
      sendWindow(s, snap, cur, p.device_time_ns());
      return;
    }
    const bool clientHas = p.has_window() && p.epoch() == s.window_epoch && p.window() == s.window_no;
    if (!clientHas && Clock::now() - s.window_at > std::chrono::duration<double, std::milli>(cfg.resend_ms))
      sendWindow(s, snap, s.chain.empty() ? cur : s.chain.front(), p.device_time_ns());
  }

  void onSession(Session& s, const wire::Envelope& e) {
    s.last_heard = Clock::now();
    switch (e.body_case()) {
      case wire::Envelope::kPose: onPose(s, e.pose()); break;
      case wire::Envelope::kSetGoal: {
        const Eigen::Vector3d g = fromWire(e.set_goal().goal());
        if (!g.allFinite()) {
          spdlog::warn("session {}: goal with a non-finite coordinate ignored", s.id);
          break;
        }
        spdlog::info("session {}: new goal ({}, {}, {})", s.id, g.x(), g.y(), g.z());
        post(Job{Job::Goal, s.id, g});
        break;
      }
      case wire::Envelope::kMoveObstacle: {
        const auto& m = e.move_obstacle();
        if (!fromWire(m.xyz()).allFinite() || !fromWire(m.rpy()).allFinite()) {
          spdlog::warn("session {}: obstacle pose with a non-finite number ignored", s.id);
          break;
        }
        if (m.obstacle() >= scene.obstacles.size()) {
          spdlog::warn("session {}: no obstacle {}", s.id, m.obstacle());
          break;
        }
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.translation() = fromWire(m.xyz());
        pose.linear() = (Eigen::AngleAxisd(m.rpy().z(), Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(m.rpy().y(), Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(m.rpy().x(), Eigen::Vector3d::UnitX()))
                            .toRotationMatrix();
        spdlog::info("session {}: obstacle {} moves to ({}, {}, {})", s.id, m.obstacle(), m.xyz().x(), m.xyz().y(),
                     m.xyz().z());
        post(Job{Job::Obstacle, s.id, {}, pose, m.obstacle()});
        break;
      }
      case wire::Envelope::kSetMethod:
        s.method = e.set_method().method();
        post(Job{Job::Method, s.id, {}, {}, 0, s.method});
        break;
      case wire::Envelope::kStats: {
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
        const auto snap = snapshot(s.id);
        st->set_epoch(snap.epoch);
        send(s, r, wire::Stream::Control);
        break;
      }
      case wire::Envelope::kBye: closeSession(s.id, "bye"); break;
      case wire::Envelope::kHeartbeat: break;
      default: break;
    }
  }

  void onDatagram(std::span<const std::uint8_t> d, wire::PeerId peer) {
    wire::Envelope e;
    if (peer == 0) {  // the transport could not name the sender
      count(wire::FrameStatus::Forged);
      return;
    }
    if (auto it = by_peer.find(peer); it != by_peer.end()) {
      Session& s = sessions.at(it->second);
      const auto st = s.link.unpack(d, e);
      if (st == wire::FrameStatus::Ok) {
        onSession(s, e);
        return;
      }
      // A client that restarted on the same port says Hello under the pre-shared key.
      wire::Envelope h;
      wire::SecureLink probe;
      probe.setKey(cfg.key);
      if (probe.unpack(d, h, false) == wire::FrameStatus::Ok && h.body_case() == wire::Envelope::kHello) {
        s.link.counters().forged -= st == wire::FrameStatus::Forged ? 1 : 0;
        onHello(h, peer);
        return;
      }
      count(st);
      return;
    }
    const auto st = handshake.unpack(d, e, false);
    if (st == wire::FrameStatus::VersionMismatch && e.body_case() == wire::Envelope::kHello) {
      onHello(e, peer);  // refuses with the reason
      return;
    }
    if (st != wire::FrameStatus::Ok) {
      count(st);
      return;
    }
    if (e.body_case() == wire::Envelope::kHello) onHello(e, peer);
    else count(wire::FrameStatus::Forged);  // not a session's, not a hello
  }

  // One datagram: nothing a datagram does may stop the server.
  void handle(std::span<const std::uint8_t> d, wire::PeerId peer) {
    try {
      onDatagram(d, peer);
    } catch (const std::exception& ex) {
      spdlog::error("datagram from {} dropped: {}", transport->peerName(peer), ex.what());
      count(wire::FrameStatus::Malformed);
    }
  }

  void housekeeping() {
    const auto now = Clock::now();
    std::vector<std::uint64_t> idle;
    for (auto& [id, s] : sessions)
      if (now - s.last_heard > std::chrono::duration<double>(cfg.session_timeout_s)) idle.push_back(id);
    for (auto id : idle) closeSession(id, "silent");
    if (recent_nonces.size() > 100000) recent_nonces.clear();
    if (view) maybeSummarize();
  }
};

PlanningServer::PlanningServer(const Scene& scene, const std::string& file, const ServerConfig& cfg)
    : impl_(std::make_unique<Impl>(scene, file, cfg)) {
  planner::KauthamPlanner check(scene);
  if (check.solve() != planner::PlanStatus::Solved)
    spdlog::warn("{}: {} (sessions will get no channel until the goal moves)", scene.name, check.message());
}

PlanningServer::~PlanningServer() = default;

std::uint16_t PlanningServer::port() const noexcept { return impl_->udp_port; }
std::string PlanningServer::describe() const { return impl_->transport->describe(); }
std::string PlanningServer::viewUrl() const { return impl_->view ? impl_->view->url() : std::string(); }

ServerTotals PlanningServer::totals() const {
  std::lock_guard<std::mutex> l(impl_->totals_mutex);
  ServerTotals t = impl_->totals;
  t.oversized += impl_->transport->oversized();
  return t;
}

void PlanningServer::run(const std::atomic<bool>& stop) {
  Impl& I = *impl_;
  std::thread worker([&] { I.worker(); });
  if (I.view) {
    I.view->start();
    spdlog::info("overview on {}", I.view->url());
  }
  // 20 ms at most between looks at the stop flag and the housekeeping.
  auto last = Clock::now();
  const auto on = [&I](std::span<const std::uint8_t> d, wire::PeerId peer) { I.handle(d, peer); };
  while (!stop.load()) {
    I.transport->receive(20, on);
    if (Clock::now() - last > std::chrono::milliseconds(200)) {
      I.housekeeping();
      I.transport->flush();
      last = Clock::now();
    }
  }
  {
    std::lock_guard<std::mutex> l(I.jobs_mutex);
    I.stopping = true;
  }
  I.jobs_cv.notify_all();
  worker.join();
  if (I.view) I.view->stop();
}

}  // namespace ariadne::server
