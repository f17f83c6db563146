#pragma once
// What the client's threads hand each other, and nothing else they share: windows of guidance
// (network → loop), poses (loop → network), worlds (world thread → loop), through triple
// buffers: the loop never waits and never allocates for them. The watchdog is fed by the
// network thread (one atomic) and read by the loop.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "ariadne/client/watchdog.h"
#include "ariadne/common/collision.h"
#include "ariadne/guidance/ball_guidance.h"
#include "ariadne/guidance/cell_model.h"
#include "ariadne/guidance/channel_guidance.h"
#include "ariadne/guidance/path_guidance.h"
#include "ariadne/guidance/clearance.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/haptic/triple_buffer.h"

namespace ariadne::client {

using Vec3 = Eigen::Vector3d;

// One window's guidance, built on the network thread, read by the loop. Never moved: the channel
// method points at the model beside it.
struct Bundle {
  std::uint64_t session = 0, epoch = 0, window = 0;
  std::uint64_t serial = 0;  // the link's count of windows installed, from 1 (a session record's key)
  guidance::CellModel model;
  std::vector<std::int32_t> ids;  // model id of each local cell
  Vec3 goal = Vec3::Zero();
  std::optional<Eigen::Quaterniond> slice;  // SE3: the orientation the cells were planned at
  std::optional<double> cut;                // SE2: the heading the cells are unrolled at (radians)
  guidance::ChannelGuidance channels;
  guidance::BallGuidance balls;
  guidance::PathGuidance path;
  guidance::GuidanceMethod* method = nullptr;  // nullptr: nothing to guide along in this window

  // The server's cell id of local cell c, -1 for none. Real-time safe.
  std::int32_t idOf(std::int32_t c) const noexcept {
    return c >= 0 && std::size_t(c) < ids.size() ? ids[std::size_t(c)] : -1;
  }
};

// The user's state as the loop saw it, for the next pose datagram.
struct PoseSample {
  std::int64_t t_ns = 0;
  Vec3 q = Vec3::Zero(), v = Vec3::Zero();
  std::int32_t cell = -1;  // model id
  // SE3 with a device that senses orientation: the object's, scene frame.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  bool has_orientation = false;
  bool valid = false;
};

// One tick as the trace records it (--trace): written by the loop each tick when tracing, read
// by the TraceWriter's thread at the trace rate. Scene metres, device newtons.
struct TraceSample {
  double t_s = 0;
  Vec3 device = Vec3::Zero();  // the device's scene position
  Vec3 q = Vec3::Zero();       // the robot the user sees (the proxy with contact on)
  Vec3 force = Vec3::Zero();   // sent to the device, after the filter and the watchdog's fade
  Vec3 method = Vec3::Zero();  // the guidance method's force, kept off the walls, before the filter
  Vec3 contact = Vec3::Zero();
  guidance::ForceParts parts;  // `method` by the paper's terms (device newtons): they sum to it
  double gain = 1;             // the watchdog's fade
  std::int32_t cell = -1;
  std::uint8_t state = 0;  // guidance::GuidanceState
  bool link_up = true;
};

// What the person sees and the report checks against: the operator's map and the collision
// model, rebuilt on the world thread when the goal or an obstacle moves.
struct WorldSlot {
  std::unique_ptr<haptic::SimulatedOperator> op;
  std::unique_ptr<CollisionChecker> checker;
  // nullptr when guidance keeps no clearance. Shared: a new goal among the same obstacles keeps
  // the field (it depends on the obstacles alone); the loop reads it, never drops the last owner.
  std::shared_ptr<const guidance::ClearanceField> clearance;
  std::uint64_t serial = 0;  // the world thread's count of worlds built, from 1; the first world 0
};

struct Handoff {
  haptic::TripleBuffer<Bundle> bundles;
  haptic::TripleBuffer<PoseSample> poses;
  haptic::TripleBuffer<TraceSample> trace;  // only with --trace
  haptic::TripleBuffer<WorldSlot> worlds;   // produced by the world thread only, after the loop made the first
  LinkWatchdog watchdog;
  std::atomic<std::int64_t> loop_start_ns{0};  // 0 until the loop runs: requests wait for it
};

}  // namespace ariadne::client
