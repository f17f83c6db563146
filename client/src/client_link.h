#pragma once
// The client's side of the link, on the network thread: the transport, the session's secure link,
// the handshake and reconnects, poses out at the pose rate, answers and window chunks in, the
// watchdog fed. It owns every figure of the link; the loop never waits on it.
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "ariadne/client/client.h"
#include "ariadne/common/histogram.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/guidance/safety.h"
#include "ariadne/wire/channel_codec.h"
#include "ariadne/wire/handshake.h"
#include "ariadne/wire/link.h"
#include "ariadne/wire/transport.h"
#include "client_view.h"
#include "handoff.h"
#include "world_thread.h"

namespace ariadne::client {

class SessionRecorder;

// The link's figures for the report (read after the network thread ended).
struct LinkFigures {
  LatenessHistogram rtt;
  PoseCoder coder;  // which poses went out, and why
  std::uint64_t poses_sent = 0, answers = 0, windows_complete = 0, reconnects = 0, session_changes = 0;
  std::uint64_t epochs_seen = 0;  // model epochs the client received windows of (over all sessions)
  std::uint64_t slices_seen = 0;  // SE3: orientations the windows were planned at, each change counted
  double quality_min = 1.0, quality_now = 1.0, last_rtt_ms = 0;
  double longest_silence_s = 0;  // the longest gap between valid datagrams while the loop ran
  wire::LinkCounters counters;
  wire::TransportStats transport;
};

class ClientLink {
 public:
  // Setup: opens the transport (impaired when the configuration says so). Throws as
  // netsim::makeClientTransport does.
  // caps: the device's, sent in the Hello.
  ClientLink(const ClientConfig& cfg, const DeviceCapabilities& caps);

  // Setup: the handshake (ClientConfig's contract: ClientRefused, std::runtime_error, InputError).
  void connect();
  // Set by the first session and never changed after: the loop reads them without a lock.
  const Scene& scene() const noexcept { return scene_; }
  const guidance::WorkspaceMapping& mapping() const noexcept { return mapping_; }
  std::uint64_t session() const noexcept { return session_; }
  const std::string& sceneFile() const noexcept { return scene_file_; }  // as loaded (the server's or --scene)
  const std::string& sceneSha() const noexcept { return scene_sha_; }
  std::string describe() const { return transport_->describe(); }

  // The network thread's body: runs until `stop`. Not real-time (SCHED_OTHER): the loop never
  // waits on it. `view` may be null.
  void serve(Handoff& handoff, WorldThread& world, ClientView* view, const guidance::GuidanceGains& gains,
             const std::atomic<bool>& stop);
  // Setup, before serve(): --record's recorder, handed each window and request (nullptr: none).
  void record(SessionRecorder* recorder) noexcept { recorder_ = recorder; }
  // After serve(): tells the server the session ends.
  void bye();
  LinkFigures figures() const;

 private:
  // Sends the attempt's next copy when one is due.
  void sayHelloIfDue(std::int64_t now);
  // Takes an answer to the attempt: true for a Welcome, whose session is now this link's; false
  // for anything else (a Challenge has made the next copy due). A busy server is asked again
  // after kBusyRetryS; other refusals and another version throw ClientRefused.
  bool takeWelcome(std::span<const std::uint8_t> d, std::int64_t now);
  static constexpr double kBusyRetryS = 0.5;
  void send(wire::Envelope& e, wire::Stream stream = wire::Stream::Control);
  // serve()'s steps.
  void sendRequestsDue(std::int64_t now);
  void watchSilence(std::int64_t now);
  void sendPoseIfDue(std::int64_t now);
  // Every pose while an answer is overdue (a keep-alive or its answer lost, the link down): the
  // watchdog lives on the answers, and 250 Hz of tries is what the link had without the coding.
  bool answerOverdue(std::int64_t now) const noexcept;
  // The link's round trip as last measured: the newest answer's, or the handshake's before any.
  double rttS() const noexcept { return std::max(attempt_.rttS(), f_.last_rtt_ms * 1e-3); }
  static constexpr double kOverdueKeepalives = 1.5;  // an answer is overdue after this many keep-alives
  void onDatagram(std::span<const std::uint8_t> d);
  bool takeReconnect(std::span<const std::uint8_t> d);
  void onAnswer(std::int64_t echo, std::int64_t now);
  void onChunk(const wire::ChannelUpdate& chunk);

  const ClientConfig& cfg_;
  std::unique_ptr<wire::ClientTransport> transport_;
  wire::SecureLink link_;
  std::array<std::uint8_t, 65536> rx_{};
  // From the handshake.
  Scene scene_;
  double heading_radius_ = 0;  // SE2: the robot's swing, the arc measure's radius (0: not SE2)
  std::string scene_sha_, scene_file_;
  guidance::WorkspaceMapping mapping_;
  std::uint64_t session_ = 0;
  std::uint32_t update_period_us_ = 4000;
  bool static_world_ = false;
  // While serve() runs.
  Handoff* handoff_ = nullptr;
  WorldThread* world_ = nullptr;
  ClientView* view_ = nullptr;
  guidance::GuidanceGains gains_;
  std::optional<wire::WindowAssembler> assembler_;
  wire::HelloAttempt attempt_;
  std::int64_t next_pose_ = 0, last_heard_ = 0;
  std::size_t next_goal_change_ = 0, next_obstacle_move_ = 0;
  bool link_down_ = false, have_window_ = false;
  std::optional<Eigen::Quaterniond> last_slice_;  // the newest window's
  std::uint64_t have_epoch_ = 0, have_window_no_ = 0, last_epoch_ = 0;
  std::uint64_t windows_installed_ = 0;  // Bundle::serial of the last
  SessionRecorder* recorder_ = nullptr;
  // Figures.
  LinkFigures f_;
  std::array<std::int64_t, 100> sent_ring_{};
  std::array<char, 100> acked_ring_{};
  std::size_t ring_pos_ = 0;
  std::array<double, 32> recent_rtt_ms_{};
  std::size_t rtt_pos_ = 0;
};

}  // namespace ariadne::client
