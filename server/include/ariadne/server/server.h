#pragma once
// The planning server: owns the C-space model, plans one harmonic function per goal (sessions on
// the same goal share it) on a worker thread, publishes immutable snapshots, and serves every
// session from one transport (a UDP socket with Boost.Asio, or Cyclone DDS) on the network
// thread: it answers each pose at once and pushes a window of the local channel ahead of the user
// when the user's cell or the model epoch changes. docs/protocol.md.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "ariadne/common/scene.h"
#include "ariadne/netsim/impair.h"
#include "ariadne/wire/frame.h"
#include "ariadne/wire/transport.h"

namespace ariadne::server {

struct ServerConfig {
  // UDP: where to bind (port 0: any free one, see PlanningServer::port); DDS: the domain (the
  // scene's name names the topics).
  wire::TransportConfig transport{wire::TransportKind::Udp, "127.0.0.1", 0, "", 0};
  std::optional<wire::Key> key;  // nullopt: insecure (no tags)
  int window_ahead = 16;         // cells along the descent in a window, at least
  int window_refresh = 4;        // a new window once the user is this many cells along (a window of window_ahead)
  double window_margin = 2;      // a window reaches this many times what the link needs ahead (speed × delay)
  int window_max_cells = 512;    // cells along the descent in a window, at most
  bool static_world = false;     // no obstacle moves: clients keep guiding from their cache over a silent link
  double resend_ms = 60;         // re-send a window the client has not completed by then
  double slice_step_deg = 5;     // SE3: re-plan the slice once the object turned this far from it
  double session_timeout_s = 2;  // forget a session silent this long (a client sends 250 poses/s)
  int max_sessions = 64;
  int max_sessions_per_source = 16;       // from one address (UDP) or client key (DDS)
  std::uint32_t update_period_us = 4000;  // what the client may expect between answers
  netsim::Impairment impairment;          // a bad network in front of the transport (tests, drills)
  std::string view;                       // HOST:PORT of the overview page (docs/view.md); "" = none
  std::string view_token;                 // what its pages must carry; "" = none on loopback, a random one off it

  // Reads a YAML file of the fields above (except key, host and port). Throws InputError naming
  // the file, line and field for an unknown field or a bad value.
  static ServerConfig load(const std::string& path, ServerConfig base);
};

struct ServerTotals {
  std::uint64_t sessions = 0, poses = 0, windows = 0, datagrams_out = 0;
  std::uint64_t forged = 0, replayed = 0, malformed = 0, oversized = 0, refused = 0;
  std::uint64_t challenges = 0;  // Hellos answered with a cookie to bring back
};

class PlanPool;
class Sessions;
class Overview;

class PlanningServer {
 public:
  // Setup: binds the socket (and the view's address) and checks the scene plans (throws
  // InputError / std::invalid_argument / std::runtime_error).
  PlanningServer(const Scene& scene, const std::string& scene_file, const ServerConfig& cfg);
  ~PlanningServer();
  PlanningServer(const PlanningServer&) = delete;
  PlanningServer& operator=(const PlanningServer&) = delete;

  std::uint16_t port() const noexcept;  // UDP only; 0 over DDS
  std::string describe() const;         // where it serves, for the first log line
  std::string viewUrl() const;          // the overview page, "" without one
  // Serves until *stop becomes true. The worker thread runs inside.
  void run(const std::atomic<bool>& stop);
  ServerTotals totals() const;

 private:
  std::unique_ptr<wire::ServerTransport> transport_;
  std::unique_ptr<PlanPool> plans_;     // the worker thread's
  std::unique_ptr<Sessions> sessions_;  // the network thread's
  std::unique_ptr<Overview> overview_;  // with a view; stops before what it reads
};

}  // namespace ariadne::server
