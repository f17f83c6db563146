// Fuzz target: the bytes as one received datagram (docs/protocol.md, "Framing and security").
// The first byte selects the receiver: bit 0 insecure (no tag: the protobuf parser, the version and
// replay checks are reached by most inputs; keyed, most inputs are Forged), bit 1 replay checking
// (off as for handshake messages), bits 2-3 the receiver's session id (0..3). The rest is the
// datagram, given to wire::open under the key and without one, and to SecureLink::unpack twice.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "ariadne/wire/frame.h"
#include "ariadne/wire/link.h"
#include "fuzz_check.h"

using namespace ariadne::wire;

namespace {

Key fixedKey() {
  Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = std::uint8_t(i * 7 + 1);
  return k;
}

std::uint64_t count(const LinkCounters& c, FrameStatus s) {
  switch (s) {
    case FrameStatus::Ok: return c.received;
    case FrameStatus::Oversized: return c.oversized;
    case FrameStatus::TooShort:
    case FrameStatus::Forged: return c.forged;
    case FrameStatus::Replayed: return c.replayed;
    case FrameStatus::Malformed: return c.malformed;
    case FrameStatus::VersionMismatch: return c.version;
  }
  FUZZ_CHECK(!"unknown FrameStatus");
  return 0;
}

// unpack, and what must hold of its result and its counters.
FrameStatus unpackChecked(SecureLink& link, std::span<const std::uint8_t> d, Envelope& out, bool replay) {
  const LinkCounters before = link.counters();
  const FrameStatus s = link.unpack(d, out, replay);
  const LinkCounters& after = link.counters();
  FUZZ_CHECK(after.received + after.dropped() == before.received + before.dropped() + 1);  // counted once
  FUZZ_CHECK(count(after, s) == count(before, s) + 1);                                     // under its kind
  FUZZ_CHECK(after.sent == before.sent);
  FUZZ_CHECK((s == FrameStatus::Oversized) == (d.size() > kMaxDatagram));
  if (s == FrameStatus::Ok) {
    FUZZ_CHECK(out.body_case() != Envelope::BODY_NOT_SET);
    FUZZ_CHECK(out.protocol_version() == kProtocolVersion);
    if (replay) FUZZ_CHECK(out.session_id() == link.session());
  }
  if (link.key() && d.size() <= kMaxDatagram && d.size() < kTagBytes + 1) FUZZ_CHECK(s == FrameStatus::TooShort);
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const Key key = fixedKey();
  const std::uint8_t mode = data[0];
  const bool insecure = mode & 1, replay = mode & 2;
  const std::uint64_t session = (mode >> 2) & 3;
  const std::span<const std::uint8_t> d(data + 1, size - 1);
  const std::optional<Key> k = insecure ? std::nullopt : std::optional<Key>(key);

  // Framing alone, both ways.
  std::span<const std::uint8_t> payload;
  const FrameStatus keyed = open(d, std::optional<Key>(key), payload);
  if (keyed == FrameStatus::Ok) {
    FUZZ_CHECK(payload.size() + kTagBytes == d.size() && payload.data() == d.data());
  }
  std::span<const std::uint8_t> plain;
  const FrameStatus bare = open(d, std::optional<Key>(), plain);
  FUZZ_CHECK((bare == FrameStatus::Ok) == (d.size() <= kMaxDatagram));
  if (bare == FrameStatus::Ok) FUZZ_CHECK(plain.data() == d.data() && plain.size() == d.size());

  // The link, as server and client receive.
  SecureLink link;
  link.setKey(k);
  link.setSession(session);
  Envelope out;
  const FrameStatus first = unpackChecked(link, d, out, replay);
  const FrameStatus framing = insecure ? bare : keyed;
  if (framing != FrameStatus::Ok) FUZZ_CHECK(first == framing);
  // The same datagram again: a replay once accepted (with replay checking), else the same verdict.
  Envelope again;
  const FrameStatus second = unpackChecked(link, d, again, replay);
  if (first == FrameStatus::Ok && replay) FUZZ_CHECK(second == FrameStatus::Replayed);
  else FUZZ_CHECK(second == first);

  // What was accepted survives a re-send: packed by a peer with the same key, it opens as the same
  // message (unless re-encoding made it longer than a datagram: e.g. a 5-byte negative int32).
  if (first == FrameStatus::Ok) {
    SecureLink peer, back;
    peer.setKey(k);
    back.setKey(k);
    peer.setSession(out.session_id());
    back.setSession(out.session_id());
    Envelope copy = out;
    const auto bytes = peer.pack(copy);
    Envelope round;
    const FrameStatus s = back.unpack(bytes, round, true);
    if (bytes.size() <= kMaxDatagram) {
      FUZZ_CHECK(s == FrameStatus::Ok);
      FUZZ_CHECK(round.SerializeAsString() == copy.SerializeAsString());
    } else {
      FUZZ_CHECK(s == FrameStatus::Oversized);
    }
  }
  return 0;
}
