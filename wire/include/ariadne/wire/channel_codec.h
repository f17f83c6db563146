#pragma once
// A window of cells on the wire: the server cuts the cells ahead of the user out of its model and
// encodes them as ChannelUpdate envelopes that each fit one datagram, tag included; the client
// collects the chunks of a window (in any order, duplicates ignored) and builds the CellModel its
// 1 kHz loop reads. Runs on the network threads, not on the loop.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "ariadne.pb.h"
#include "ariadne/guidance/cell_model.h"

namespace ariadne::wire {

struct MovedObstacle {
  std::uint32_t index = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

struct WindowInfo {
  std::uint64_t session_id = 0;
  std::uint64_t epoch = 0;
  std::uint64_t window = 0;
  std::int32_t current_cell = -1;
};

// Envelopes (seq left 0 for the sender to set) whose serialized size plus a tag stays within
// kMaxDatagram. Cell ids are the model's. Throws std::invalid_argument for an id outside the model.
// The moved obstacles ride in the first chunk, method 1's path points next, in chunk order, then
// the cells.
std::vector<Envelope> encodeWindow(const guidance::CellModel& model, std::span<const std::int32_t> ids,
                                   const WindowInfo& info, std::span<const Eigen::Vector3d> path = {},
                                   std::span<const MovedObstacle> moved = {});

// Collects one window's chunks.
class WindowAssembler {
 public:
  // What a chunk did.
  enum class Result : std::uint8_t { Added, Duplicate, Complete, Stale, Malformed };
  // dim and bounds come from the handshake's scene summary.
  WindowAssembler(int dim, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
  // Chunks of an older (epoch, window) than the one in progress are stale; a newer one restarts.
  Result add(const ChannelUpdate& chunk);
  bool complete() const noexcept { return received_ == chunks_ && chunks_ > 0; }
  // The window as a model with local indices (neighbours outside the window dropped), and the
  // model id of each local cell. Only when complete(); throws std::logic_error otherwise, and
  // std::invalid_argument (naming the field) for a window the guidance and the collision world
  // cannot take: a goal, cell centre or size, path point or moved obstacle's position that is
  // not finite, a cell of no extent, a potential that is NaN or -inf. Once build() succeeded,
  // path() and movedObstacles() hold finite values only.
  guidance::CellModel build(std::vector<std::int32_t>* ids = nullptr) const;
  // Method 1's path as the window carried it (all chunks, in order), scene frame.
  std::vector<Eigen::Vector3d> path() const;
  std::int32_t currentCell() const noexcept;          // model id the window was built around
  std::vector<MovedObstacle> movedObstacles() const;  // as the window carried them
  std::uint64_t epoch() const noexcept { return epoch_; }
  std::uint64_t window() const noexcept { return window_; }

 private:
  int dim_;
  Eigen::Vector3d lo_, hi_;
  std::uint64_t epoch_ = 0, window_ = 0;
  bool started_ = false;
  std::uint32_t chunks_ = 0, received_ = 0;
  std::vector<char> have_;
  std::vector<ChannelUpdate> parts_;
};

}  // namespace ariadne::wire
