#pragma once
// The client's report: what the loop and the link measured, as the JSON keys users and tools
// read (docs/operations.md lists them).
#include <nlohmann/json.hpp>

#include "ariadne/client/client.h"
#include "ariadne/haptic/loop.h"
#include "client_link.h"
#include "guidance_loop.h"

namespace ariadne::client {

struct RunFigures {
  const ClientConfig& cfg;
  const std::string& scene_name;
  const haptic::LoopStats& stats;
  haptic::LoopResult result;
  const LoopFigures& loop;
  const LinkFigures& link;
  const LinkWatchdog& watchdog;
  std::uint64_t worlds_built;
  const haptic::PluginDevice* device;  // nullptr: the view's mouse
};

nlohmann::json clientReport(const RunFigures& r);

}  // namespace ariadne::client
