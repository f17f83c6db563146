#pragma once
// A window of cells on the wire: the server cuts the cells ahead of the user out of its model and
// encodes them as ChannelUpdate envelopes that each fit one datagram, tag included; the client
// collects the chunks of a window (in any order, duplicates ignored) and builds the CellModel its
// 1 kHz loop reads. Runs on the network threads, not on the loop.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/guidance/cell_model.h"

namespace ariadne::wire {

struct MovedObstacle {
  std::uint32_t index = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};
// The same obstacles moved to the same poses (to 1e-12), in the same order.
bool sameMoves(const std::vector<MovedObstacle>& a, const std::vector<MovedObstacle>& b) noexcept;

struct WindowInfo {
  std::uint64_t session_id = 0;
  std::uint64_t epoch = 0;
  std::uint64_t window = 0;
  std::int32_t current_cell = -1;
  // SE3: the orientation the window's cells were planned at (the plan's slice).
  std::optional<Eigen::Quaterniond> slice;
  // SE2: the heading the guidance unrolls the turn at (the plan's, radians in [-π, π)).
  std::optional<double> heading_cut;
};

// Envelopes (seq left 0 for the sender to set) whose serialized size plus a tag stays within
// kMaxDatagram. Cell ids are the model's. Throws std::invalid_argument for an id outside the model.
// The moved obstacles ride in the first chunk, method 1's path points next, in chunk order, then
// the cells.
std::vector<Envelope> encodeWindow(const guidance::CellModel& model, std::span<const std::int32_t> ids,
                                   const WindowInfo& info, std::span<const Eigen::Vector3d> path = {},
                                   std::span<const MovedObstacle> moved = {});

// Collects the chunks of the two newest windows at once: on a link with jitter the chunks of
// consecutive windows arrive interleaved, and a window that restarted collection at the first
// chunk of the next would complete only when the server paused.
class WindowAssembler {
 public:
  // What a chunk did.
  enum class Result : std::uint8_t { Added, Duplicate, Complete, Stale, Malformed };
  // dim and bounds come from the handshake's scene summary.
  WindowAssembler(int dim, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
  // Chunks of the window completed last or an older one are stale (duplicates of that window:
  // Duplicate); a window newer than both in collection takes the older one's place.
  Result add(const ChannelUpdate& chunk);
  // A window completed, and nothing newer has completed since: build() and the accessors
  // below read it. It stays while one newer window collects; a third one takes its slot.
  bool complete() const noexcept { return done_ >= 0; }
  // The completed window as a model with local indices (neighbours outside the window dropped),
  // and the model id of each local cell. Only when complete(); throws std::logic_error otherwise,
  // and std::invalid_argument (naming the field) for a window the guidance and the collision
  // world cannot take: a goal, cell centre or size, path point or moved obstacle's position that
  // is not finite, a cell of no extent, a potential that is NaN or -inf, a slice that is not a
  // unit quaternion (to 1e-6), a heading cut outside [-π, π]. Once build() succeeded,
  // path() and movedObstacles() hold finite values only.
  guidance::CellModel build(std::vector<std::int32_t>* ids = nullptr) const;
  // Method 1's path as the window carried it (all chunks, in order), scene frame.
  std::vector<Eigen::Vector3d> path() const;
  std::int32_t currentCell() const noexcept;          // model id the window was built around
  std::vector<MovedObstacle> movedObstacles() const;  // as the window carried them
  // The slice the window was planned at (SE3), normalised; nullopt when it carries none.
  std::optional<Eigen::Quaterniond> slice() const;
  // The heading the guidance unrolls the turn at (SE2); nullopt when it carries none.
  std::optional<double> headingCut() const;
  // The completed window's chunks in order (a session record keeps them to rebuild the window).
  // Only when complete(); throws std::logic_error otherwise.
  const std::vector<ChannelUpdate>& chunks() const { return ready().parts; }
  // The completed window's (epoch, window); before any, the newest in collection.
  std::uint64_t epoch() const noexcept;
  std::uint64_t window() const noexcept;

 private:
  struct Slot {
    bool used = false;
    std::uint64_t epoch = 0, window = 0;
    std::uint32_t chunks = 0, received = 0;
    std::vector<char> have;
    std::vector<ChannelUpdate> parts;
  };
  static bool before(std::uint64_t e1, std::uint64_t w1, std::uint64_t e2, std::uint64_t w2) noexcept {
    return e1 < e2 || (e1 == e2 && w1 < w2);
  }
  const Slot& ready() const;  // the completed slot; throws std::logic_error when none
  const Slot* shown() const noexcept;

  int dim_;
  Eigen::Vector3d lo_, hi_;
  Slot slots_[2];
  int done_ = -1;                                   // the completed slot, -1 for none
  bool any_done_ = false;                           // a window completed at some time
  std::uint64_t done_epoch_ = 0, done_window_ = 0;  // the newest window completed
};

}  // namespace ariadne::wire
