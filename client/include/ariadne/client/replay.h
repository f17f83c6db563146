#pragma once
// ariadne-replay: a session recorded with the client's --record, run again through the same
// force stage (contact, guidance, the one filter) from the same readings, windows and worlds,
// tick by tick; the forces it computes are compared with the ones the device was sent.
// docs/record.md.
#include <Eigen/Core>
#include <cstdint>
#include <istream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ariadne::client {

struct ReplayOptions {
  std::string scene_file;               // "": the file the record names
  std::vector<std::string> model_dirs;  // searched after the record's own
  double tolerance_n = 0;               // a force within this of the recorded one matches (0: exactly)
};

struct ReplayResult {
  std::string scene;
  std::uint64_t ticks = 0;       // tick records read
  std::uint64_t compared = 0;    // ticks whose force was computed and compared
  std::uint64_t mismatched = 0;  // of those, beyond the tolerance
  std::uint64_t fault_ticks = 0, windows = 0, worlds = 0, requests = 0;
  double max_difference_n = 0;  // the largest difference in any component
  std::int64_t first_mismatch_tick = -1;
  Eigen::Vector3d first_recorded = Eigen::Vector3d::Zero(), first_replayed = Eigen::Vector3d::Zero();
  bool complete = false;  // the record ends with its end record (the client stopped, not killed)
  bool passed() const noexcept { return mismatched == 0 && compared > 0; }
  nlohmann::json toJson() const;
};

// Setup work, not real time. Throws InputError naming the file and the byte offset for a record
// that cannot be read (not a record, truncated inside a record, a window or world a tick needs
// that comes nowhere before it, ticks lost while recording), or a scene that is not the one
// recorded; std::invalid_argument for a header this build cannot replay.
ReplayResult replaySession(const std::string& path, const ReplayOptions& options = {});
// The same from a stream (`name` for messages: the file it came from).
ReplayResult replaySession(std::istream& in, const std::string& name, const ReplayOptions& options = {});

}  // namespace ariadne::client
