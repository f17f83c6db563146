#pragma once
// The client's real-time loop body: takes the newest window and world by pointer swaps, renders
// the method's guidance, fades it with the watchdog, commands the device, publishes the pose for
// the network thread and, every 16th tick, a sample for the live view. Everything it touches is
// prepared in the constructor; tick() allocates nothing, takes no lock and never throws.
#include <atomic>
#include <cstdint>
#include <optional>

#include "ariadne/client/client.h"
#include "ariadne/haptic/fault_device.h"
#include "ariadne/guidance/renderer.h"
#include "ariadne/haptic/contact.h"
#include "ariadne/haptic/hand.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/guidance/heading.h"
#include "ariadne/haptic/turning.h"
#include "client_view.h"
#include "force_stage.h"
#include "session_recorder.h"
#include "handoff.h"

namespace ariadne::client {

// What the loop measured, for the report.
struct LoopFigures {
  int collisions = 0;
  bool completed = false;
  double max_penetration_m = 0;  // contact on: the deepest the device went beyond the proxy (scene m)
  double completed_at_s = 0, peak_force_n = 0, min_gain = 1;
  double max_return_step_n = 0;  // the largest tick-to-tick force change while guidance returns
  std::uint64_t out_of_window_ticks = 0, guided_ticks = 0;  // ticks the user was outside the cached cells
  std::uint64_t window_end_ticks = 0;  // ticks held at the window's last cell, the next window late
  std::uint64_t worlds_taken = 0;
  double max_turn_deg =
      0;  // SE3: the most the object turned from the scene's init orientation; SE2: the robot's heading
  Vec3 goal = Vec3::Zero(), end = Vec3::Zero();  // scene frame
  // The device failing (DeviceFaultPolicy): ticks it read badly, episodes of that, the first
  // problem and its tick, the largest force its motors held on such a tick, whether it ended the run.
  std::uint64_t device_fault_ticks = 0, device_first_fault_tick = 0;
  int device_faults = 0;
  const char* device_first_fault = "none";
  double device_force_in_fault_n = 0;
  bool device_ended_run = false;
};

class GuidanceLoop {
 public:
  // Setup: the first world made and taken, the renderer and watchdog configured for the device's
  // capabilities; a simulated stylus (stylus: the device's simulation hooks, nullptr for a real
  // device) is placed at the scene's start. device: opened, nullptr with the view's mouse.
  // Throws std::invalid_argument for bad parameters.
  GuidanceLoop(const ClientConfig& cfg, const Scene& scene, const guidance::WorkspaceMapping& mapping,
               const guidance::GuidanceGains& gains, Handoff& handoff, ClientView* view, haptic::HapticDevice* device,
               haptic::SimulatedStylus* stylus, SessionRecorder* recorder = nullptr);
  double maxForce() const noexcept { return caps_.max_force; }
  // What the loop reads and commands (the fault injector, when planned); not with the mouse.
  haptic::HapticDevice& device() noexcept { return *dev_; }
  // The contact renderer the world thread prepares each new collision world for (nullptr: off).
  const haptic::ContactRenderer* contact() const noexcept { return cfg_.contact ? &stage_.contactRenderer() : nullptr; }

  // One tick of the 1 kHz loop. Real-time safe: no allocation, no lock, no throw; a non-finite
  // force becomes zero, the force is clamped at the device's limit, the guidance fades with the
  // watchdog when the link is stale. clock_problem: the device's clock failed this tick
  // ("stalled"; nullptr: it did not), which is handled as a failing device.
  haptic::TickResult tick(std::uint64_t tick, double t, double dt, const char* clock_problem = nullptr) noexcept;
  // After the loop.
  LoopFigures figures() const;
  // Any thread: episodes of a failing device so far, and the newest one's problem and tick (for
  // the one line the client logs of each, off the loop's thread).
  int deviceFaults() const noexcept { return device_faults_.load(std::memory_order_acquire); }
  const char* deviceFault() const noexcept { return device_fault_.load(std::memory_order_relaxed); }
  std::uint64_t deviceFaultTick() const noexcept { return device_fault_tick_.load(std::memory_order_relaxed); }
  const char* deviceName() const noexcept { return dev_->name(); }

 private:
  // The user's position and velocity; the device's problem (nullptr: none).
  const char* readUser(std::uint64_t tick, double dt, Vec3& p, Vec3& v) noexcept;
  haptic::TickResult deviceFailing(std::uint64_t tick, double t, double dt, const Vec3& p, const Vec3& v,
                                   const char* problem) noexcept;
  // --record: what this tick read and commanded. Real-time safe (a slot in the recorder's ring).
  void record(std::uint64_t tick, double t, double dt, const Vec3& p, const Vec3& v, double gain, double damping,
              double resume, std::uint8_t flags, const Vec3& f) noexcept;
  void publishPose(std::int64_t now_ns, const Vec3& q, const Vec3& vq) noexcept;
  // SE3: the object's orientation from the device's gimbal (the simulated hand turns it first).
  void readOrientation(double t) noexcept;
  // SE2: the stylus's yaw as the third axis (TurningAxes), after position and velocity read Ok.
  void readTurn(Vec3& p, Vec3& v) noexcept;
  // SE2: the device-frame turn that brings a reading p onto the person's map, which is unrolled at
  // the world's cut while the mapping's arc is zero at init's heading: a whole turn or none.
  double mapShift(const Vec3& p) const noexcept;
  // SE2: the force's turn as a torque, or (no torque) the heading shown to the simulated person.
  haptic::DeviceStatus command(const Vec3& f, const Vec3& p) noexcept;
  // The robot the user sees as the scene holds it (SE2: the heading in radians), for the server
  // and the outputs.
  Vec3 sceneOf(const Vec3& q) const noexcept {
    return heading_radius_ > 0 ? guidance::headingInRadians(q, heading_radius_) : q;
  }
  void publishView(std::uint64_t tick, double t, const Vec3& q, const Vec3& qd, const Vec3& f, double gain) noexcept;
  void publishTrace(double t, const Vec3& q, const Vec3& qd, const Vec3& f, const Vec3& fc, double gain) noexcept;

  const ClientConfig& cfg_;
  const Scene& scene_;
  const guidance::WorkspaceMapping& mapping_;
  Handoff& h_;
  ClientView* view_;
  const bool mouse_, guides_;                           // guides_: a method that renders (not none)
  haptic::HapticDevice* device_;                        // the device itself (nullptr: the mouse)
  haptic::SimulatedStylus* stylus_;                     // its simulation hooks (nullptr: a real device)
  DeviceCapabilities caps_;                             // the device's (the mouse: the defaults)
  std::optional<haptic::FaultInjectingDevice> faulty_;  // with cfg.device_faults, wrapping device_
  haptic::HapticDevice* dev_ = nullptr;                 // what the loop reads and commands
  bool device_failing_ = false;
  double resume_ = 1;  // after a failure (DeviceFaultPolicy::Wait): the force's ramp back in
  std::atomic<int> device_faults_{0};
  std::atomic<const char*> device_fault_{"none"};
  std::atomic<std::uint64_t> device_fault_tick_{0};
  ForceStage stage_;
  SessionRecorder* recorder_;                           // --record (nullptr: none)
  std::uint64_t bundle_serial_ = 0, world_serial_ = 0;  // what the loop renders from, for the record
  haptic::MonotonicClock clock_;
  haptic::SimulatedOperator* op_ = nullptr;
  CollisionChecker* checker_ = nullptr;
  const Bundle* bundle_ = nullptr;
  std::uint64_t bundles_taken_ = 0;
  haptic::ContactEpisodes contacts_;
  double tol_ = 0, last_gain_ = 1;
  Vec3 last_f_ = Vec3::Zero();
  // The view's mouse (DeviceKind::Mouse): the page sends at most 60 positions a second.
  Vec3 mouse_q_, mouse_p_, mouse_v_ = Vec3::Zero();
  std::uint64_t mouse_tick_ = 0;  // when the last position came
  // SE3 with a device that senses orientation: the object is the scene's init orientation
  // turned as the stylus is from its home.
  bool senses_orientation_ = false;
  Eigen::Quaterniond init_q_ = Eigen::Quaterniond::Identity(), object_q_ = Eigen::Quaterniond::Identity();
  double set_off_t_ = -1;  // when the simulated person set off (the turn is timed from it)
  // SE2 with a device that senses its stylus's orientation: the yaw turns the robot.
  std::optional<haptic::TurningAxes> turning_;
  double heading_radius_ = 0, heading_period_ = 0;               // SE2: the arc's radius and turn (scene m)
  Vec3 last_q_ = Vec3::Zero();                                   // the robot the user saw last (the report's end)
  double shown_arc_ = std::numeric_limits<double>::quiet_NaN();  // SE2 without torque: the heading shown (device arc)
  LoopFigures f_;
};

}  // namespace ariadne::client
