#pragma once
// The handshake, written once for every peer (client, link test, benchmarks, scripted test
// peers): the client's Hello, the server's Welcome or Refused, and what a client takes from the
// answer. Handshake datagrams are sealed under the pre-shared key and carry no session yet; the
// nonces bind a Welcome to its Hello, and both nonces key the session. The protocol version is
// checked here. Network threads and setup only. docs/protocol.md.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "ariadne.pb.h"
#include "ariadne/common/device_capabilities.h"
#include "ariadne/wire/frame.h"
#include "ariadne/wire/version.h"

namespace ariadne::wire {

using Nonce = std::array<std::uint8_t, kNonceBytes>;

struct HelloParams {
  std::uint32_t protocol_version = kProtocolVersion;  // tests speak others to be refused
  Method method = METHOD_CHANNELS;
  std::string client_name = "ariadne-client";
  DeviceCapabilities caps;  // the device the scene is mapped into
};

// Fills `out` with a Hello under a fresh nonce and returns the nonce. Throws when the operating
// system has no random bytes.
Nonce makeHello(const HelloParams& p, Envelope& out);
// The same with a nonce the caller chose (scripted peers, fuzz seeds).
void makeHello(const HelloParams& p, const Nonce& nonce, Envelope& out);

// Server side: the capability record a Hello carries.
DeviceCapabilities capsOf(const Hello& h);
// Server side: a Welcome to `hello` for session `session`.
void makeWelcome(const Hello& hello, std::uint64_t session, const Nonce& server_nonce, std::uint32_t update_period_us,
                 const SceneSummary& scene, Envelope& out);
// Server side: no session, with the code peers act on and the reason people read.
void makeRefused(RefusalCode code, const std::string& reason, Envelope& out);
// Server side: the session key for the Hello's nonce and the server's.
Key serverSessionKey(const Key& psk, const Hello& hello, const Nonce& server_nonce);

// What an answer to a Hello said.
struct Answer {
  enum class Kind : std::uint8_t {
    Ignored,          // not for this Hello (another Hello's Welcome, a forged or torn datagram)
    Welcome,          // the session is open: the fields below are set
    Refused,          // the server said no: code and reason
    VersionMismatch,  // the server speaks another protocol version (server_version)
  } kind = Kind::Ignored;
  std::uint64_t session = 0;
  std::uint32_t update_period_us = 0;
  std::optional<Key> session_key;  // with a pre-shared key
  SceneSummary scene;
  RefusalCode code = REFUSAL_UNSPECIFIED;
  std::string reason;
  std::uint32_t server_version = 0;
};

// Client side: opens `datagram` under the pre-shared key (nullopt: insecure) and reads it as an
// answer to the Hello that carried `nonce`, spoken at `version`. Never throws for what the
// datagram holds.
Answer acceptWelcome(std::span<const std::uint8_t> datagram, const std::optional<Key>& psk, std::uint32_t version,
                     const Nonce& nonce);

}  // namespace ariadne::wire
