#pragma once
// The client's live view (docs/view.md): the scene, the cached local channel coloured by
// potential, the current and next cell, the method's own figures (local path, attracting balls,
// solution path), the user and the force, the link state. Three threads meet here and none waits
// on the 1 kHz loop: the loop publishes a ViewSample through a triple buffer at screen rate, the
// network thread hands over each new window under a mutex only it and the view thread take, and
// the view thread (ariadne::view::ViewServer) makes the frames. In "try it without a device"
// mode the page's mouse drives the user through another triple buffer, back to the loop.
#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "ariadne/common/scene.h"
#include "ariadne/guidance/mapping.h"
#include "ariadne/haptic/triple_buffer.h"
#include "ariadne/view/view_server.h"

namespace ariadne::client {

using haptic::TripleBuffer;
using ViewVec = Eigen::Vector3d;

// What the loop shows, every few ticks. Plain values only: copied into a triple-buffer slot.
struct ViewSample {
  std::uint64_t tick = 0;
  double t_s = 0;
  ViewVec q = ViewVec::Zero();       // the user (with contact on, the proxy), scene frame
  ViewVec device = ViewVec::Zero();  // with contact on: where the device is, beyond the proxy in a wall
  bool contact = false;
  ViewVec force = ViewVec::Zero();  // the force rendered (or, with the mouse, that would be), device N
  double gain = 1;                  // the watchdog's
  bool link_up = true;
  std::uint8_t fade = 0;              // client::FadeReason: why the gain is below 1
  std::uint8_t state = 0;             // guidance::GuidanceState
  std::int32_t cell = -1, next = -1;  // channels: model cell ids; balls/path: ball or segment index
  std::array<ViewVec, 6> local_path{};
  int local_path_count = 0;
  std::uint64_t epoch = 0, window = 0;  // the window the loop renders from
  int collisions = 0;
  bool completed = false;
  // SE2 on a device that renders no torque: the heading shown (radians); NaN: none.
  double target_heading = std::numeric_limits<double>::quiet_NaN();
  bool valid = false;
};

// One cell of a window as the page draws it.
struct ViewCell {
  std::int32_t id = -1, next = -1;  // model ids; next: the descent (eq. 6), -1 at the goal
  ViewVec centre = ViewVec::Zero(), size = ViewVec::Zero();
  double potential = 0;
  std::uint8_t cls = 0;  // CellClass
};

// A window, as the network thread built it.
struct ViewChannel {
  std::uint64_t epoch = 0, window = 0;
  std::vector<ViewCell> cells;
  std::vector<ViewVec> path;                      // method 1: the solution path
  std::vector<std::pair<ViewVec, double>> balls;  // method 2: ball centres b_i and cell widths w_i
  ViewVec goal = ViewVec::Zero();
  std::vector<std::pair<std::uint32_t, Eigen::Isometry3d>> moved;  // obstacles away from the scene's pose
};

class ClientView {
 public:
  // Setup: binds the address (throws view::ViewError), so a bad --view fails before the handshake.
  // `token`: see view::ViewServer.
  explicit ClientView(const std::string& address, const std::string& token = "");
  ~ClientView() { stop(); }  // the view thread reads the members below: it ends first
  ClientView(const ClientView&) = delete;
  ClientView& operator=(const ClientView&) = delete;
  // Setup: the routes, then the view thread. `device` is "sim" or "mouse".
  void start(const Scene& scene, const guidance::WorkspaceMapping& mapping, const std::string& method,
             const std::string& device, double max_force, double link_timeout_s);
  void stop();

  // Loop side, real-time: fill sample() and publish(); no allocation, no lock.
  ViewSample& sample() noexcept { return samples_.back(); }
  void publish() noexcept { samples_.publish(); }
  // Loop side, real-time: the newest mouse position the page sent, if a new one came.
  bool takeMouse(ViewVec& q) noexcept;

  // Network thread: a new window. Swaps a pointer under the mutex the view thread shares (never
  // the loop's); the old window is freed outside it.
  void channel(ViewChannel c);
  // Network thread: link figures for the page.
  void linkFigures(double rtt_ms, double quality) noexcept {
    rtt_ms_.store(rtt_ms, std::memory_order_relaxed);
    quality_.store(quality, std::memory_order_relaxed);
  }

  std::string url() const { return server_.url(); }
  // What the server sent and what the pages said they drew (any thread).
  nlohmann::json report() const;

 private:
  std::string frame(std::uint64_t& cursor);
  std::string sceneJson() const;
  void onMessage(std::string_view text);
  void takeMousePoint(const nlohmann::json& point);
  void takeRendered(const nlohmann::json& m);

  view::ViewServer server_;
  Scene scene_;
  guidance::WorkspaceMapping mapping_;
  std::string method_, device_;
  double max_force_ = 3.3, link_timeout_s_ = 0.1;
  TripleBuffer<ViewSample> samples_;
  TripleBuffer<ViewVec> mouse_;
  // Network thread ↔ view thread.
  mutable std::mutex channel_mutex_;
  std::shared_ptr<const ViewChannel> channel_;
  std::uint64_t channel_version_ = 0;
  std::atomic<double> rtt_ms_{0}, quality_{1};
  // View thread only (and report() after stop()).
  ViewSample last_{};
  std::string channel_json_;
  std::vector<ViewCell> cells_;
  std::uint64_t channel_json_version_ = 0;
  bool have_first_ = false;
  ViewVec first_q_ = ViewVec::Zero();
  std::set<std::int32_t> cells_shown_;
  // What report() reads, from any thread.
  std::atomic<std::uint64_t> pages_rendered_{0}, mouse_moves_{0}, bad_messages_{0}, cells_shown_count_{0};
  std::atomic<double> marker_travel_{0};
};

}  // namespace ariadne::client
