#pragma once
// One side's view of a session's datagrams. pack() stamps version, session and sequence and
// seals; unpack() opens, parses, checks the version and the replay window, in that order, and
// counts every drop. Network threads only.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/wire/frame.h"

namespace ariadne::wire {

struct LinkCounters {
  std::uint64_t received = 0, sent = 0;
  std::uint64_t forged = 0, replayed = 0, malformed = 0, oversized = 0, version = 0;
  std::uint64_t dropped() const noexcept { return forged + replayed + malformed + oversized + version; }
};

class SecureLink {
 public:
  // key: the pre-shared key for the handshake, the session key after it; nullopt = insecure.
  void setKey(const std::optional<Key>& key) {
    key_ = key;
    mac_.reset();
    if (key) mac_.emplace(*key);
  }
  void setSession(std::uint64_t id) {
    session_ = id;
    replay_.reset();
  }
  std::uint64_t session() const noexcept { return session_; }
  // The version stamped on what this side sends (tests speak other versions to be refused).
  void setVersion(std::uint32_t v) noexcept { version_ = v; }
  const std::optional<Key>& key() const noexcept { return key_; }

  // Serialised and sealed datagram of e (its header fields are overwritten).
  std::vector<std::uint8_t> pack(Envelope& e);
  // Ok with `out` filled, or why the datagram was dropped (also counted). check_replay = false for
  // handshake messages, which carry no session yet.
  FrameStatus unpack(std::span<const std::uint8_t> datagram, Envelope& out, bool check_replay = true);

  const LinkCounters& counters() const noexcept { return c_; }
  LinkCounters& counters() noexcept { return c_; }

 private:
  std::optional<Key> key_;
  std::optional<Hmac> mac_;  // keyed once
  std::uint64_t session_ = 0, seq_ = 0;
  std::uint32_t version_ = kProtocolVersion;
  ReplayWindow replay_;
  LinkCounters c_;
};

}  // namespace ariadne::wire
