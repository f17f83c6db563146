#pragma once
// A session record's header (docs/record.md): what the loop's force stage was set up from, so a
// replay sets up the same one. JSON; numbers keep every bit (written with 17 digits).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ariadne/client/client.h"
#include "ariadne/common/device_capabilities.h"
#include "ariadne/common/scene.h"
#include "ariadne/guidance/mapping.h"

namespace ariadne::client {

struct HeaderInputs {
  const ClientConfig& cfg;
  const Scene& scene;
  const std::string& scene_file;  // as the client loaded it
  const std::string& scene_sha;   // raw, as wire::sha256File gives it
  const guidance::WorkspaceMapping& mapping;
  const DeviceCapabilities& caps;  // the loop's: the device's own
  std::uint64_t session;
};
nlohmann::json recordHeader(const HeaderInputs& in);

struct RecordedSetup {
  std::string ariadne_version;
  std::uint32_t protocol = 0;
  std::string scene_file, scene_sha, scene_name;
  std::vector<std::string> model_dirs;
  wire::Method method = wire::METHOD_CHANNELS;
  bool contact = true, paper_local_paths = false;
  haptic::ContactParams contact_params;
  double wall_reach = 0.5;
  guidance::WorkspaceMapping mapping;
  DeviceCapabilities caps;
  std::uint64_t session = 0;
};
// The scene file's SHA-256 as the header writes it (hex). Throws as wire::sha256File does.
std::string sceneDigest(const std::string& file);
// Throws std::invalid_argument naming the key that is missing or holds the wrong type.
RecordedSetup parseRecordHeader(const nlohmann::json& j);

}  // namespace ariadne::client
