#pragma once
// A UDP socket bound to 127.0.0.1 on a free port, for the link benchmarks.
#include <arpa/inet.h>
#include <sys/socket.h>

namespace ariadne::bench {

// The socket's descriptor; *bound (if given) gets its address.
inline int loopbackUdpSocket(sockaddr_in* bound) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  if (bound) *bound = a;
  return fd;
}

}  // namespace ariadne::bench
