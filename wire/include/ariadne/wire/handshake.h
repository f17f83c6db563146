#pragma once
// The handshake, written once for every peer (client, link test, benchmarks, scripted test
// peers). A client's attempt is one nonce, resent with backoff until answered; the server keeps
// nothing for a Hello until it carries a cookie, a keyed hash of the source address
// under a secret of this server run (DTLS's HelloVerifyRequest): a Challenge hands it out, and a
// Hello with a valid cookie opens the session. Handshake datagrams are sealed under the
// pre-shared key and carry no session yet; the nonces bind a Welcome to its attempt, and both
// nonces key the session. The protocol version is checked here. Network threads and setup only.
// docs/protocol.md.
#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/common/device_capabilities.h"
#include "ariadne/wire/frame.h"
#include "ariadne/wire/link.h"
#include "ariadne/wire/transport.h"
#include "ariadne/wire/version.h"

namespace ariadne::wire {

using Nonce = std::array<std::uint8_t, kNonceBytes>;

struct HelloParams {
  std::uint32_t protocol_version = kProtocolVersion;  // tests speak others to be refused
  Method method = METHOD_CHANNELS;
  std::string client_name = "ariadne-client";
  DeviceCapabilities caps;  // the device the scene is mapped into
};

// Fills `out` with a Hello under `nonce` (no cookie, attempt time 0: scripted peers, fuzz seeds).
void makeHello(const HelloParams& p, const Nonce& nonce, Envelope& out);

// Server side: the capability record a Hello carries.
DeviceCapabilities capsOf(const Hello& h);
// Server side: a Welcome to `hello` for session `session`.
void makeWelcome(const Hello& hello, std::uint64_t session, const Nonce& server_nonce, std::uint32_t update_period_us,
                 const SceneSummary& scene, Envelope& out);
// Server side: the cookie a Hello must bring back.
void makeChallenge(const Hello& hello, const std::string& cookie, Envelope& out);
// Server side: no session, with the code peers act on and the reason people read.
void makeRefused(RefusalCode code, const std::string& reason, Envelope& out);
// Server side: the session key for the Hello's nonce and the server's.
Key serverSessionKey(const Key& psk, const Hello& hello, const Nonce& server_nonce);

// What an answer to a Hello said.
struct Answer {
  enum class Kind : std::uint8_t {
    Ignored,          // not for this attempt (another attempt's Welcome, a forged or torn datagram)
    Challenge,        // say Hello again with the cookie (HelloAttempt does it at once)
    Welcome,          // the session is open: the fields below are set
    Refused,          // the server said no: code and reason
    VersionMismatch,  // the server speaks another protocol version (server_version)
  } kind = Kind::Ignored;
  std::uint64_t session = 0;
  std::uint32_t update_period_us = 0;
  bool static_world = false;       // the server moves no obstacle
  std::optional<Key> session_key;  // with a pre-shared key
  SceneSummary scene;
  RefusalCode code = REFUSAL_UNSPECIFIED;
  std::string reason;
  std::uint32_t server_version = 0;
  std::string cookie;        // Challenge
  std::int64_t echo_ns = 0;  // Challenge, Welcome: the client time of the copy answered
};

// Client side: opens `datagram` under the pre-shared key (nullopt: insecure) and reads it as an
// answer to the attempt with `nonce`, spoken at `version`. Never throws for what the datagram
// holds.
Answer acceptAnswer(std::span<const std::uint8_t> datagram, const std::optional<Key>& psk, std::uint32_t version,
                    const Nonce& nonce);

// Client side: one attempt to open a session. Every copy of its Hello carries the same nonce
// and attempt time, so the server opens at most one session for it and a Welcome to any copy is
// the answer. Copies are resent with backoff from an initial timeout that follows the round
// trip measured from the echoes (0.25 s before any), growing ×1.5 to at most 1 s: a long link
// gets several copies in flight, a lossy one another chance each interval. The cookie is kept
// for the next attempt (it stays valid a minute or two at the same server), so a reconnect takes
// one round trip. Network threads and setup only.
class HelloAttempt {
 public:
  HelloAttempt(const HelloParams& p, const std::optional<Key>& psk);
  // A new attempt from now on: a fresh nonce, a later attempt time. `resume` names the session
  // the client still holds (0: none), which a server that still has it keeps.
  void begin(std::int64_t now_ns, std::uint64_t resume = 0);
  bool due(std::int64_t now_ns) const noexcept { return now_ns >= next_ns_; }
  std::int64_t nextDue() const noexcept { return next_ns_; }
  void retryAt(std::int64_t t_ns) noexcept { next_ns_ = t_ns; }  // e.g. after "busy
  // The next copy, sealed; schedules the one after.
  std::vector<std::uint8_t> copy(std::int64_t now_ns);
  // An answer to this attempt. A Challenge keeps the cookie and makes a copy due at once; every
  // echoed answer feeds the round-trip estimate.
  Answer take(std::span<const std::uint8_t> datagram, std::int64_t now_ns);
  const Nonce& nonce() const noexcept { return nonce_; }
  int copies() const noexcept { return copies_; }
  double rttS() const noexcept { return srtt_s_; }  // 0 before any echo; kept for the next attempt

  static constexpr double kFirstTimeoutS = 0.25, kMinTimeoutS = 0.2, kMaxTimeoutS = 1.0;

 private:
  double firstTimeoutS() const noexcept;
  HelloParams p_;
  std::optional<Key> psk_;
  SecureLink hs_;
  Nonce nonce_{};
  std::string cookie_;
  std::uint64_t attempt_us_ = 0, resume_ = 0;
  std::int64_t next_ns_ = 0, interval_ns_ = 0;
  double srtt_s_ = 0;
  int copies_ = 0;
};

// Setup, benchmarks and tests: runs `attempt` over `t` (begun here) until a Welcome, a refusal
// or `timeout_s`; returns the last answer (Kind::Ignored when none came). `last_copy`, when
// given, receives the last Hello copy sent (tests replay it).
Answer runAttempt(ClientTransport& t, HelloAttempt& attempt, double timeout_s,
                  std::vector<std::uint8_t>* last_copy = nullptr);

// Server side: stateless cookies under a random secret of this server run. A cookie proves that
// its holder receives at `source` (an address, a DDS client key); it is valid in the period it was
// made in (60 s) and the next, and no later server run accepts it. What it cannot prove, that a
// Hello is fresh, the nonces of RecentHellos and the attempt time do.
class CookieJar {
 public:
  CookieJar();  // throws when the operating system has no random bytes
  std::string make(const std::string& source, std::int64_t now_ns) const;
  bool valid(const std::string& cookie, const std::string& source, std::int64_t now_ns) const;
  static constexpr std::int64_t kPeriodNs = 60'000'000'000;
  static constexpr std::size_t kBytes = 16;

 private:
  std::string at(std::int64_t period, const std::string& source) const;
  Hmac mac_;
};

// Server side: the nonces of the Hellos that opened sessions while their cookies can still be
// valid, so that a copy or a replay of one opens nothing new. Bounded: at most `capacity`, each
// kept 130 s (two cookie periods and some).
class RecentHellos {
 public:
  explicit RecentHellos(std::size_t capacity = 16384) : capacity_(capacity) {}
  // The session the nonce opened, when it is remembered.
  std::optional<std::uint64_t> find(const std::string& nonce, std::int64_t now_ns);
  // False when full of nonces still in their time (the caller refuses: too many new sessions).
  bool remember(const std::string& nonce, std::uint64_t session, std::int64_t now_ns);
  std::size_t size() const noexcept { return by_nonce_.size(); }
  static constexpr std::int64_t kKeepNs = 130'000'000'000;

 private:
  void expire(std::int64_t now_ns);
  std::size_t capacity_;
  std::unordered_map<std::string, std::uint64_t> by_nonce_;
  std::deque<std::pair<std::int64_t, std::string>> order_;
};

}  // namespace ariadne::wire
