#pragma once
// The haptic client of the split system: the 1 kHz loop renders guidance from a cached window of
// the local channel; a network thread exchanges poses and channel updates with the planning
// server over UDP (Boost.Asio). The loop never waits on the network: windows reach it through a
// lock-free triple buffer, poses leave it through another, and a watchdog fades the guidance
// when the link goes quiet. docs/protocol.md.
#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ariadne/haptic/operator.h"
#include "ariadne/proto/impair.h"
#include "ariadne/haptic/watchdog.h"
#include "ariadne/proto/frame.h"

namespace ariadne::haptic {

// The server said no (version mismatch, server full, ...): the reason is in what().
struct ClientRefused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct GoalChange {
  double at_s = 0;  // since the loop started
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
};

struct ObstacleMove {
  double at_s = 0;                                // since the loop started
  std::uint32_t obstacle = 0;                     // index in the scene's obstacle list
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // new position; the orientation becomes identity
};

struct ClientConfig {
  std::string transport = "udp";      // udp | dds
  std::string scene_name;             // dds: the scene whose server to find
  int dds_domain = 0;
  std::string host = "127.0.0.1";
  std::uint16_t port = 7700;
  std::optional<wire::Key> key;       // nullopt: insecure
  std::string method = "channels";    // none, path, balls, channels
  std::string scene_file;             // "": the file the server names (same machine)
  bool until_goal = false;
  double max_seconds = 120;
  double goal_tolerance = 0;          // scene metres; 0 = 1 % of the longest bounds extent
  double pose_rate_hz = 250;
  double handshake_timeout_s = 5;
  double rehello_s = 0.25;            // while the link is down, say Hello this often
  WatchdogConfig watchdog;
  std::uint64_t seed = 1;
  std::vector<GoalChange> goal_changes;
  std::vector<ObstacleMove> obstacle_moves;
  bool realtime = true;               // ask for SCHED_FIFO and mlockall
  OperatorParams op;                  // the simulated operator (--device sim)
  wire::Impairment impairment;        // a bad network in front of the transport (tests, drills)
  std::uint32_t protocol_version = wire::kProtocolVersion;  // tests speak others
  std::string view;                   // HOST:PORT of the live view (docs/view.md); "" = none
  std::string device = "sim";         // sim: simulated device and operator; mouse: the view's mouse
};

class HapticClient {
 public:
  // Setup: opens the socket (and binds the view's address). Throws std::invalid_argument for a
  // bad configuration, view::ViewError for a view address that cannot be bound.
  explicit HapticClient(const ClientConfig& cfg);
  ~HapticClient();
  HapticClient(const HapticClient&) = delete;
  HapticClient& operator=(const HapticClient&) = delete;

  // Setup: the handshake. Throws ClientRefused with the server's reason, std::runtime_error on
  // timeout, InputError when the scene file is missing or differs from the server's.
  void connect();
  // Runs the simulated device and operator (or, with device "mouse", the view's mouse) in the
  // 1 kHz loop until the goal (with until_goal), max_seconds or *stop; the network thread (and
  // the view's thread) run inside. Returns the report
  // {"completed", "collisions", "time_s", "loop": {...}, "link": {...}, "channel_updates", ...,
  //  "view": {...} with a view}.
  nlohmann::json run(const std::atomic<bool>& stop);
  std::string viewUrl() const;  // the live view's page, "" without one

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ariadne::haptic
