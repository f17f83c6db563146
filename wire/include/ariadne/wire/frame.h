#pragma once
// Datagram framing and authentication: envelope bytes, then an HMAC-SHA256 tag (OpenSSL) under a
// pre-shared key or the session key derived from it; a sliding replay window per sender. The
// network threads call these; none of it runs on the 1 kHz loop.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ariadne/wire/version.h"

namespace ariadne::wire {

using Key = std::array<std::uint8_t, 32>;

// Reads a key file: the key as hex on one line (`(umask 077; openssl rand -hex 32 > key)`), at
// least 16 bytes, in a regular file of at most kMaxKeyBytes that only its owner may read or write
// (as ssh asks of private keys). Throws InputError naming the file, line and problem.
Key loadKeyFile(const std::string& path);
// Parses hex; std::nullopt when it is not even-length hex of 16 to 64 bytes.
std::optional<std::vector<std::uint8_t>> parseHex(const std::string& text);

// The session key: HMAC(psk, "ariadne session" ‖ client nonce ‖ server nonce).
Key sessionKey(const Key& psk, std::span<const std::uint8_t> client_nonce, std::span<const std::uint8_t> server_nonce);

// HMAC-SHA256 under one key, keyed once: OpenSSL's one-shot HMAC() fetches the algorithm and
// sets the key on every call, which costs more than the hash of a small datagram.
class Hmac {
 public:
  explicit Hmac(const Key& key);
  ~Hmac();
  Hmac(Hmac&&) noexcept;
  Hmac& operator=(Hmac&&) noexcept;
  std::array<std::uint8_t, kTagBytes> tag(std::span<const std::uint8_t> data) const;

 private:
  struct Ctx;
  std::unique_ptr<Ctx> ctx_;
};

// What became of a received datagram.
enum class FrameStatus : std::uint8_t { Ok, Oversized, TooShort, Forged, Replayed, Malformed, VersionMismatch };
const char* toString(FrameStatus s) noexcept;

// Appends the tag of `bytes` under `key` (nullopt / nullptr: insecure mode, no tag).
void seal(std::vector<std::uint8_t>& datagram, const std::optional<Key>& key);
void seal(std::vector<std::uint8_t>& datagram, const Hmac* mac);
// Checks size and tag; on Ok `payload` is the envelope bytes (without the tag).
FrameStatus open(std::span<const std::uint8_t> datagram, const std::optional<Key>& key,
                 std::span<const std::uint8_t>& payload);
FrameStatus open(std::span<const std::uint8_t> datagram, const Hmac* mac, std::span<const std::uint8_t>& payload);

// Accepts each sequence number once, within a window of the kSize below the highest seen: a
// ring of bit words (RFC 6479), so that the window can be wide without shifting it bit by bit.
// Older or repeated numbers are replays. Wide because a long link with jitter reorders: at 1 s
// one way with 200 ms of jitter a datagram can arrive 200 behind the newest, and a 64-wide
// window dropped half of what survived the loss.
class ReplayWindow {
 public:
  static constexpr std::uint64_t kWords = 32;
  // One word of the ring is the one being filled, so the window is a word short of the ring.
  static constexpr std::uint64_t kSize = 64 * (kWords - 1);
  bool accept(std::uint64_t seq) noexcept;
  std::uint64_t highest() const noexcept { return highest_; }
  void reset() noexcept {
    highest_ = 0;
    words_ = {};
    any_ = false;
  }

 private:
  std::uint64_t highest_ = 0;
  std::array<std::uint64_t, kWords> words_{};
  bool any_ = false;
};

// SHA-256 of a scene file's bytes (OpenSSL), as raw bytes: how a client checks its scene against
// the server's. Streamed, and bounded like loadScene (kMaxSceneBytes); throws InputError when the
// file cannot be read, is not a regular file or is over the limit.
std::string sha256File(const std::string& path);

// The key a tool runs with: the key file's, or none with --insecure. Throws std::invalid_argument
// when both or neither are given (the message names --insecure), InputError for a bad file.
std::optional<Key> keyOption(const std::string& key_file, bool insecure);

// 16 bytes from the operating system's random source (OpenSSL RAND_bytes). Throws on failure.
std::array<std::uint8_t, kNonceBytes> randomNonce();

}  // namespace ariadne::wire
