#pragma once
// The protocol over Cyclone DDS. A server serves one scene on one domain; a client finds it by
// the scene's name alone (the topics are named after the scene), so several servers with
// different scenes and several clients share a domain. Each stream has its own topic and QoS:
//   control  reliable, volatile, keep last 32;
//   pose     best effort, keep last 64 per client (a late wake-up loses nothing), with a deadline;
//   channel  reliable, transient-local, keep last 64 per client: a client that joins late or
//            reconnects gets the current window at once.
// The standard CYCLONEDDS_URI configures interfaces and discovery (configs/dds/).
#include <memory>
#include <string>

#include "ariadne/wire/transport.h"

namespace ariadne::wire {

struct DdsSettings {
  int domain = 0;
  double pose_deadline_s = 0.1;  // a pose or an answer at least this often (DDS deadline QoS)
};

// Setup: a participant on the domain and the scene's topics. Throws std::runtime_error with
// Cyclone's reason.
std::unique_ptr<ServerTransport> makeDdsServer(const std::string& scene_name, const DdsSettings& s = {});
std::unique_ptr<ClientTransport> makeDdsClient(const std::string& scene_name, const DdsSettings& s = {});
// n client sessions on one participant, each under its own key (the link test).
std::unique_ptr<ClientGroup> makeDdsClientGroup(const std::string& scene_name, const DdsSettings& s, std::size_t n);

}  // namespace ariadne::wire
