#pragma once
// The haptic client of the split system: the 1 kHz loop renders guidance from a cached window of
// the local channel; a network thread exchanges poses and channel updates with the planning
// server over UDP (Boost.Asio) or Cyclone DDS. The loop never waits on the network: windows
// reach it through a lock-free triple buffer, poses leave it through another, and a watchdog
// fades the guidance when the link goes quiet. docs/protocol.md.
#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/client/pose_coder.h"
#include "ariadne/client/watchdog.h"
#include "ariadne/haptic/contact.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/plugin_device.h"
#include "ariadne/netsim/impair.h"
#include "ariadne/wire/frame.h"
#include "ariadne/wire/transport.h"

namespace ariadne::client {

// The server said no (version mismatch, server full, ...): the reason is in what().
struct ClientRefused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What moves the user: the simulated device (the "sim" plug-in) and operator, the live view's
// mouse, or another device plug-in (by name or by file; docs/devices.md).
enum class DeviceKind : std::uint8_t { Sim, Mouse, Plugin };
// Setup: "sim", "mouse" or another plug-in's name (Plugin); throws std::invalid_argument naming
// --device for a name that cannot be a plug-in's.
DeviceKind deviceKindOf(const std::string& name);
const char* toString(DeviceKind d) noexcept;  // "sim", "mouse", "plugin"

// What the loop does when the device fails (a status other than Ok, a non-finite or impossible
// position): the force is zeroed in that tick either way; then the run ends (the tool exits 5)
// or the loop waits, holding zero force, and resumes with guidance faded back in when the
// device reads well again.
enum class DeviceFaultPolicy : std::uint8_t { Exit, Wait };
// Setup: "exit" or "wait"; throws std::invalid_argument naming --on-device-fault otherwise.
DeviceFaultPolicy deviceFaultPolicyOf(const std::string& name);
const char* toString(DeviceFaultPolicy p) noexcept;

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
  // UDP: the server's host and port; DDS: the scene whose server to find, and the domain.
  wire::TransportConfig transport{wire::TransportKind::Udp, "127.0.0.1", 7700, "", 0};
  std::optional<wire::Key> key;  // nullopt: insecure
  wire::Method method = wire::METHOD_CHANNELS;
  std::string scene_file;               // "": the file the server names (same machine)
  std::vector<std::string> model_dirs;  // where a Kautham problem's models are, beyond its own folders
  bool until_goal = false;
  double max_seconds = 120;
  std::string trace;  // --trace FILE: a CSV of the run at trace_rate_hz ("" = none)
  double trace_rate_hz = 100;
  // --record FILE: the whole session (every tick's reading and force, the windows and worlds it
  // rendered from) for ariadne-replay; "" = none. docs/record.md.
  std::string record;
  double goal_tolerance = 0;  // scene metres; 0 = 1 % of the longest bounds extent
  double pose_rate_hz = 250;  // poses are offered at this rate; the coding picks which go out
  PoseCodingConfig pose_coding;
  // The first session must open within this; an attempt's Hello is resent with backoff (0.2–1 s,
  // following the round trip), so a 2 s round trip at 30 % loss connects well within it.
  double handshake_timeout_s = 15;
  WatchdogConfig watchdog;
  std::uint64_t seed = 1;
  std::vector<GoalChange> goal_changes;
  std::vector<ObstacleMove> obstacle_moves;
  bool realtime = true;                                     // ask for SCHED_FIFO and mlockall
  haptic::OperatorParams op;                                // the simulated operator (DeviceKind::Sim)
  netsim::Impairment impairment;                            // a bad network in front of the transport (tests, drills)
  std::uint32_t protocol_version = wire::kProtocolVersion;  // tests speak others
  std::string view;                                         // HOST:PORT of the live view (docs/view.md); "" = none
  std::string view_token;  // what the view's pages must carry; "" = none on loopback, a random one off it
  DeviceKind device = DeviceKind::Sim;
  std::string device_name;     // DeviceKind::Plugin: the plug-in found by name (--device NAME) ...
  std::string device_plugin;   // ... or its file (--device-plugin PATH)
  std::string device_options;  // the plug-in's own options (--device-options), "" = none
  // Faults the device injects on schedule (haptic::FaultPlan, e.g. "fault@3000";
  // tests and drills); "" = none.
  std::string device_faults;
  DeviceFaultPolicy on_device_fault = DeviceFaultPolicy::Exit;
  // Contact forces from the cached world: a proxy keeps the robot the user sees out of the
  // obstacles and the hand feels the walls (docs/guidance.md). Off: obstacles are only counted.
  bool contact = true;
  haptic::ContactParams contact_params;
  // Guidance keeps clearance: within this many robot radii of an obstacle no guiding force
  // points into it and a wall penalty pushes back (0: off; docs/guidance.md).
  double wall_reach = 0.5;
  bool paper_local_paths = false;  // local channels: the paper's axis-aligned local paths
};

class ClientLink;
class ClientView;

class HapticClient {
 public:
  // Setup: loads and opens the device (its capabilities go in the Hello), opens the socket (and
  // binds the view's address). Throws std::invalid_argument for a bad configuration,
  // haptic::DevicePluginError for a plug-in not found or refused, haptic::DeviceError for a
  // device that cannot be opened, view::ViewError for a view address that cannot be bound.
  explicit HapticClient(const ClientConfig& cfg);
  ~HapticClient();
  HapticClient(const HapticClient&) = delete;
  HapticClient& operator=(const HapticClient&) = delete;

  // Setup: the handshake. Throws ClientRefused with the server's reason, std::runtime_error on
  // timeout, InputError when the scene file is missing or differs from the server's.
  void connect();
  // Runs the simulated device and operator (or, with DeviceKind::Mouse, the view's mouse) in the
  // 1 kHz loop until the goal (with until_goal), max_seconds or *stop; the network thread, the
  // world thread (and the view's thread) run inside. Returns the report
  // {"completed", "collisions", "time_s", "loop": {...}, "link": {...}, "channel_updates", ...,
  //  "view": {...} with a view}.
  nlohmann::json run(const std::atomic<bool>& stop);
  std::string viewUrl() const;  // the live view's page, "" without one

 private:
  ClientConfig cfg_;
  std::unique_ptr<haptic::PluginDevice> device_;  // nullptr with the mouse
  std::unique_ptr<ClientLink> link_;              // the network side
  std::unique_ptr<ClientView> view_;              // with a view
};

}  // namespace ariadne::client
