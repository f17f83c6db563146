#pragma once
// The server's sessions, on the network thread: the handshake (Hello → Welcome or Refused), each
// session's secure link, poses answered at once, windows of the local channel pushed ahead of the
// user, requests passed to the plan pool, silent sessions closed. The totals are the only state
// other threads read (under their mutex).
#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/server/server.h"
#include "ariadne/wire/handshake.h"
#include "ariadne/wire/link.h"
#include "ariadne/wire/transport.h"
#include "lookahead.h"
#include "plan_pool.h"

namespace ariadne::server {

using Clock = std::chrono::steady_clock;
// SE3: the least time between a session's requests for a slice.
inline constexpr std::chrono::milliseconds kSliceInterval{100};

struct Session {
  std::uint64_t id = 0;
  wire::PeerId peer = 0;
  wire::SecureLink link;
  wire::Method method = wire::METHOD_CHANNELS;
  Clock::time_point last_heard;
  // The attempt that opened it: a copy of its Hello gets this Welcome again; only a Hello of a
  // later attempt may replace the session.
  std::uint64_t attempt_us = 0;
  wire::Envelope welcome;
  std::int32_t cell = -1;
  // The epoch in which this session last asked for a refinement where it stands: once an epoch.
  std::uint64_t refine_epoch = 0;
  // The window last sent.
  std::uint64_t window_epoch = 0, window_no = 0;
  bool window_sent = false;
  std::vector<std::int32_t> chain;
  std::vector<double> reach;   // along the chain from its first cell's centre to each cell's, scene m
  bool sized_by_cells = true;  // the window_ahead minimum, not the link, set its length
  std::vector<std::int32_t> ids;
  Lookahead ahead;
  Clock::time_point window_at, window_made;  // last sent, last made
  std::uint64_t windows = 0;
  // For the overview page.
  std::string client_name, address;
  Clock::time_point opened_at;
  std::uint64_t poses = 0;
  std::optional<double> rtt_ms, link_quality;  // as the client reports them
  // SE3: poses whose orientation was no rotation.
  std::uint64_t bad_orientations = 0;
  std::uint64_t orient_epoch = 0;  // the epoch of the last slice request, and when it was made
  Clock::time_point orient_at;
};

// Counters any thread may read.
class Totals {
 public:
  template <class F>
  void update(F&& f) {
    std::lock_guard<std::mutex> l(m_);
    f(t_);
  }
  ServerTotals get() const {
    std::lock_guard<std::mutex> l(m_);
    return t_;
  }
  void count(wire::FrameStatus st);  // a dropped datagram, by why

 private:
  mutable std::mutex m_;
  ServerTotals t_;
};

class Sessions {
 public:
  Sessions(const Scene& scene, const std::string& scene_file, const ServerConfig& cfg, wire::ServerTransport& transport,
           PlanPool& plans);

  // One datagram: nothing a datagram does may stop the server.
  void handle(std::span<const std::uint8_t> d, wire::PeerId peer);
  // Every housekeeping round: silent sessions closed, the planner's refusals passed on.
  void housekeeping();

  const std::map<std::uint64_t, Session>& all() const noexcept { return sessions_; }
  Totals& totals() noexcept { return totals_; }
  const Totals& totals() const noexcept { return totals_; }

 private:
  void onDatagram(std::span<const std::uint8_t> d, wire::PeerId peer);
  void onHello(const wire::Envelope& e, wire::PeerId peer);
  bool fresh(const wire::Hello& h, wire::PeerId peer, std::int64_t now_ns);
  bool admissible(const wire::Hello& h, wire::PeerId peer, guidance::WorkspaceMapping& mapping);
  void open(const wire::Hello& h, wire::PeerId peer, const guidance::WorkspaceMapping& mapping, std::int64_t now_ns);
  void refuseRequest(Session& s, const std::string& reason);
  void closeSession(std::uint64_t id, const char* why, bool keep_source = false);
  void onSession(Session& s, const wire::Envelope& e);
  void onPose(Session& s, const wire::Pose& p);
  void followOrientation(Session& s, const Snapshot& snap, const wire::Pose& p);
  void onMoveObstacle(Session& s, const wire::MoveObstacle& m);
  void onStats(Session& s);
  void makeWindow(Session& s, const Snapshot& snap, std::int32_t cur);
  bool windowDue(const Session& s, const Snapshot& snap, std::int32_t cur, bool client_has) const;
  void sendWindow(Session& s, const Snapshot& snap, std::int32_t cur, std::int64_t echo);
  void send(Session& s, wire::Envelope& e, wire::Stream stream);
  void refuse(wire::PeerId to, wire::RefusalCode code, const std::string& reason);
  wire::SceneSummary summary(const guidance::WorkspaceMapping& mapping) const;

  Scene scene_;
  std::string scene_file_, scene_sha_;
  ServerConfig cfg_;
  wire::ServerTransport& transport_;
  PlanPool& plans_;
  wire::SecureLink handshake_;  // pre-shared key, no replay window: Hello, Challenge, Welcome, Refused
  wire::CookieJar cookies_;
  wire::RecentHellos hellos_;
  std::map<std::uint64_t, Session> sessions_;
  std::map<wire::PeerId, std::uint64_t> by_peer_;
  Clock::time_point last_round_ = Clock::now();
  std::uint64_t next_id_ = 1;
  Totals totals_;
};

}  // namespace ariadne::server
