#include "ariadne/wire/frame.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/core_names.h>
#include <openssl/hmac.h>
#include <openssl/params.h>
#include <openssl/rand.h>

#include <cctype>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"

namespace ariadne::wire {

namespace {

std::array<std::uint8_t, kTagBytes> tag(const std::uint8_t* key, std::size_t keyLen, const std::uint8_t* data,
                                        std::size_t n) {
  std::array<std::uint8_t, kTagBytes> out{};
  unsigned int len = 0;
  if (!HMAC(EVP_sha256(), key, int(keyLen), data, n, out.data(), &len) || len != kTagBytes)
    throw std::runtime_error("HMAC-SHA256 failed in OpenSSL");
  return out;
}

}  // namespace

std::optional<std::vector<std::uint8_t>> parseHex(const std::string& text) {
  if (text.size() % 2 != 0 || text.size() < 32 || text.size() > 128) return std::nullopt;
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i < text.size(); i += 2) {
    auto nibble = [](char c) -> int {
      if (c >= '0' && c <= '9') return c - '0';
      c = char(std::tolower(static_cast<unsigned char>(c)));
      if (c >= 'a' && c <= 'f') return c - 'a' + 10;
      return -1;
    };
    const int hi = nibble(text[i]), lo = nibble(text[i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    out.push_back(std::uint8_t(hi * 16 + lo));
  }
  return out;
}

Key loadKeyFile(const std::string& path) {
  InputFileInfo info;
  const std::string text = readInputFile(path, kMaxKeyBytes, "key", &info);
  // As ssh does with private keys: a key others can read or replace is no secret.
  if (info.permissions & 077) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", info.permissions);
    throw InputError(path, 0,
                     std::string("permissions ") + mode +
                         " are too open (group or others may read or change the key); chmod 600 " + path);
  }
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
  const auto bytes = parseHex(line);
  if (!bytes)
    throw InputError(path, 1,
                     "expected the key as 32 to 128 hex digits on one line (umask 077; openssl rand -hex 32 > key)");
  std::string rest;
  while (std::getline(in, rest))
    if (rest.find_first_not_of(" \t\r") != std::string::npos)
      throw InputError(path, 2, "the key file has more than one line");
  // Keys of any accepted length are hashed to 32 bytes so that every key has the same shape.
  Key key{};
  unsigned int len = 0;
  EVP_Digest(bytes->data(), bytes->size(), key.data(), &len, EVP_sha256(), nullptr);
  return key;
}

Key sessionKey(const Key& psk, std::span<const std::uint8_t> client, std::span<const std::uint8_t> server) {
  static constexpr char kLabel[] = "ariadne session";
  std::vector<std::uint8_t> msg(kLabel, kLabel + sizeof(kLabel) - 1);
  msg.insert(msg.end(), client.begin(), client.end());
  msg.insert(msg.end(), server.begin(), server.end());
  return tag(psk.data(), psk.size(), msg.data(), msg.size());
}

const char* toString(FrameStatus s) noexcept {
  switch (s) {
    case FrameStatus::Ok: return "ok";
    case FrameStatus::Oversized: return "oversized";
    case FrameStatus::TooShort: return "too short";
    case FrameStatus::Forged: return "forged";
    case FrameStatus::Replayed: return "replayed";
    case FrameStatus::Malformed: return "malformed";
    case FrameStatus::VersionMismatch: return "version mismatch";
  }
  return "?";
}

struct Hmac::Ctx {
  EVP_MAC* mac = nullptr;
  EVP_MAC_CTX* ctx = nullptr;
  ~Ctx() {
    EVP_MAC_CTX_free(ctx);
    EVP_MAC_free(mac);
  }
};

Hmac::Hmac(const Key& key) : ctx_(std::make_unique<Ctx>()) {
  ctx_->mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (ctx_->mac) ctx_->ctx = EVP_MAC_CTX_new(ctx_->mac);
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
                               OSSL_PARAM_construct_end()};
  if (!ctx_->ctx || EVP_MAC_init(ctx_->ctx, key.data(), key.size(), params) != 1)
    throw std::runtime_error("HMAC-SHA256 is not available from OpenSSL");
}
Hmac::~Hmac() = default;
Hmac::Hmac(Hmac&&) noexcept = default;
Hmac& Hmac::operator=(Hmac&&) noexcept = default;

std::array<std::uint8_t, kTagBytes> Hmac::tag(std::span<const std::uint8_t> data) const {
  std::array<std::uint8_t, kTagBytes> out{};
  std::size_t len = 0;
  // A null key re-initialises with the key set at construction.
  if (EVP_MAC_init(ctx_->ctx, nullptr, 0, nullptr) != 1 || EVP_MAC_update(ctx_->ctx, data.data(), data.size()) != 1 ||
      EVP_MAC_final(ctx_->ctx, out.data(), &len, out.size()) != 1 || len != kTagBytes)
    throw std::runtime_error("HMAC-SHA256 failed in OpenSSL");
  return out;
}

void seal(std::vector<std::uint8_t>& d, const Hmac* mac) {
  if (!mac) return;
  const auto t = mac->tag(d);
  d.insert(d.end(), t.begin(), t.end());
}

void seal(std::vector<std::uint8_t>& d, const std::optional<Key>& key) {
  if (!key) return;
  const Hmac mac(*key);
  seal(d, &mac);
}

FrameStatus open(std::span<const std::uint8_t> d, const Hmac* mac, std::span<const std::uint8_t>& payload) {
  if (d.size() > kMaxDatagram) return FrameStatus::Oversized;
  if (!mac) {
    payload = d;
    return FrameStatus::Ok;
  }
  if (d.size() < kTagBytes + 1) return FrameStatus::TooShort;
  const std::size_t n = d.size() - kTagBytes;
  const auto t = mac->tag(d.first(n));
  if (CRYPTO_memcmp(t.data(), d.data() + n, kTagBytes) != 0) return FrameStatus::Forged;
  payload = d.first(n);
  return FrameStatus::Ok;
}

FrameStatus open(std::span<const std::uint8_t> d, const std::optional<Key>& key,
                 std::span<const std::uint8_t>& payload) {
  if (!key) return open(d, static_cast<const Hmac*>(nullptr), payload);
  const Hmac mac(*key);
  return open(d, &mac, payload);
}

bool ReplayWindow::accept(std::uint64_t seq) noexcept {
  if (!any_) {
    any_ = true;
    highest_ = seq;
  } else if (seq > highest_) {
    // The words the window moves past are cleared; a jump of the whole ring clears them all.
    const std::uint64_t from = highest_ >> 6, to = seq >> 6;
    for (std::uint64_t w = from + 1; w <= to && w - from <= kWords; ++w) words_[w % kWords] = 0;
    highest_ = seq;
  } else if (highest_ - seq >= kSize) {
    return false;
  }
  std::uint64_t& word = words_[(seq >> 6) % kWords];
  const std::uint64_t bit = 1ull << (seq & 63);
  if (word & bit) return false;
  word |= bit;
  return true;
}

std::string sha256File(const std::string& path) {
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed in OpenSSL");
  streamInputFile(path, kMaxSceneBytes, "scene", [&](const char* p, std::size_t n) {
    if (EVP_DigestUpdate(ctx.get(), p, n) != 1) throw std::runtime_error("SHA-256 failed in OpenSSL");
  });
  unsigned char md[32];
  unsigned int n = 0;
  if (EVP_DigestFinal_ex(ctx.get(), md, &n) != 1) throw std::runtime_error("SHA-256 failed in OpenSSL");
  return std::string(reinterpret_cast<char*>(md), n);
}

std::optional<Key> keyOption(const std::string& key_file, bool insecure) {
  if (!key_file.empty() && insecure) throw std::invalid_argument("give --key-file or --insecure, not both");
  if (key_file.empty() && !insecure)
    throw std::invalid_argument("no --key-file: refusing unauthenticated sessions (give --insecure to allow them)");
  if (insecure) return std::nullopt;
  return loadKeyFile(key_file);
}

std::array<std::uint8_t, kNonceBytes> randomNonce() {
  std::array<std::uint8_t, kNonceBytes> n{};
  if (RAND_bytes(n.data(), int(n.size())) != 1) throw std::runtime_error("no random bytes from OpenSSL");
  return n;
}

}  // namespace ariadne::wire
