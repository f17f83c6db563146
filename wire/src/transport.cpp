#include "ariadne/wire/transport.h"

#include <stdexcept>

#include "ariadne/wire/dds_transport.h"
#include "ariadne/wire/udp_transport.h"

namespace ariadne::wire {

TransportKind transportKindOf(const std::string& name) {
  if (name == "udp") return TransportKind::Udp;
  if (name == "dds") return TransportKind::Dds;
  throw std::invalid_argument("--transport: 'udp' or 'dds' (got '" + name + "')");
}

const char* toString(TransportKind k) noexcept { return k == TransportKind::Dds ? "dds" : "udp"; }

namespace {
DdsSettings ddsSettings(const TransportConfig& c) {
  if (c.scene_name.empty()) throw std::invalid_argument("--transport dds needs the scene's name");
  DdsSettings d;
  d.domain = c.dds_domain;
  return d;
}
}  // namespace

std::unique_ptr<ServerTransport> makeServerTransport(const TransportConfig& c) {
  if (c.kind == TransportKind::Dds) return makeDdsServer(c.scene_name, ddsSettings(c));
  return makeUdpServer(c.host, c.port);
}

std::unique_ptr<ClientTransport> makeClientTransport(const TransportConfig& c) {
  if (c.kind == TransportKind::Dds) return makeDdsClient(c.scene_name, ddsSettings(c));
  return makeUdpClient(c.host, c.port);
}

std::unique_ptr<ClientGroup> makeClientGroup(const TransportConfig& c, std::size_t members) {
  if (c.kind == TransportKind::Dds) return makeDdsClientGroup(c.scene_name, ddsSettings(c), members);
  return makeUdpClientGroup(c.host, c.port, members);
}

}  // namespace ariadne::wire
