#pragma once
// The wire protocol's version and limits, checked at the handshake (libfranka-common's kVersion).
#include <cstddef>
#include <cstdint>

namespace ariadne::wire {

// Bump when a change to ariadne.proto would be misread by an older peer.
// 2: stateless cookies, attempts with resent Hellos. 3: orientation in poses, the slice in windows.
inline constexpr std::uint32_t kProtocolVersion = 3;
// Largest datagram either side sends or accepts: below every path MTU we expect, so no IP
// fragmentation (docs/protocol.md).
inline constexpr std::size_t kMaxDatagram = 1200;
inline constexpr std::size_t kTagBytes = 32;  // HMAC-SHA256
inline constexpr std::size_t kNonceBytes = 16;

}  // namespace ariadne::wire
