#pragma once
// The protocol over UDP with Boost.Asio sockets: the server binds one socket for every session
// and tells peers apart by their endpoint; the client uses a connected socket. Both wait with
// poll and then drain without blocking (the lowest-latency wake-up a socket has; an Asio
// synchronous receive would ignore a receive timeout).
#include <memory>

#include "ariadne/wire/transport.h"

namespace ariadne::wire {

// Setup: binds host:port (port 0: any free one). Throws std::runtime_error naming the address.
std::unique_ptr<ServerTransport> makeUdpServer(const std::string& host, std::uint16_t port);
// Setup: resolves and connects. Throws std::runtime_error naming the address.
std::unique_ptr<ClientTransport> makeUdpClient(const std::string& host, std::uint16_t port);
// Setup: n connected sockets, one per member (the link test). Throws std::runtime_error.
std::unique_ptr<ClientGroup> makeUdpClientGroup(const std::string& host, std::uint16_t port, std::size_t n);

}  // namespace ariadne::wire
