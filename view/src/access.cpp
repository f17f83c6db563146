#include "access.h"

#include <openssl/crypto.h>
#include <openssl/rand.h>

#include <algorithm>
#include <stdexcept>

namespace ariadne::view {

namespace {

constexpr std::size_t kMinToken = 16, kMaxToken = 256;

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return out;
}

bool isDigit(char c) { return c >= '0' && c <= '9'; }
bool isNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.'; }
bool isV6Char(char c) { return std::isxdigit(static_cast<unsigned char>(c)) || c == ':' || c == '.'; }
// RFC 3986's unreserved characters: the token goes in a URL and a cookie as it is.
bool isTokenChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_' || c == '~';
}

// HOST[:PORT] as a Host header or an Origin carries it: a name or IPv4 address, or an IPv6
// address in brackets, then at most ":digits". Anything else (userinfo, a path, a second host
// glued on) is no authority at all.
struct Authority {
  std::string host;  // lower case; IPv6 with its brackets
  int port = -1;     // -1: none given
};

std::optional<Authority> parseAuthority(std::string_view s) {
  Authority a;
  std::string_view rest;
  if (!s.empty() && s.front() == '[') {
    const auto close = s.find(']');
    if (close == std::string_view::npos || close < 2) return std::nullopt;
    const auto inner = s.substr(1, close - 1);
    if (!std::all_of(inner.begin(), inner.end(), isV6Char)) return std::nullopt;
    a.host = "[" + lower(inner) + "]";
    rest = s.substr(close + 1);
  } else {
    const auto colon = s.find(':');
    const auto name = s.substr(0, colon);
    if (name.empty() || !std::all_of(name.begin(), name.end(), isNameChar)) return std::nullopt;
    a.host = lower(name);
    if (colon != std::string_view::npos) rest = s.substr(colon);
  }
  if (rest.empty()) return a;
  const auto digits = rest.substr(1);
  if (rest.front() != ':' || digits.empty() || digits.size() > 5 || !std::all_of(digits.begin(), digits.end(), isDigit))
    return std::nullopt;
  a.port = std::stoi(std::string(digits));
  if (a.port > 65535) return std::nullopt;
  return a;
}

bool sameSecret(std::string_view a, const std::string& b) {
  // Constant time over the bytes; only the length may show.
  return a.size() == b.size() && CRYPTO_memcmp(a.data(), b.data(), b.size()) == 0;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Calls f(name, value) for each "name=value" in s, split at `sep`.
template <class F>
void eachPair(std::string_view s, char sep, F f) {
  while (!s.empty()) {
    const auto end = s.find(sep);
    const auto part = trim(s.substr(0, end));
    const auto eq = part.find('=');
    if (eq != std::string_view::npos) f(part.substr(0, eq), part.substr(eq + 1));
    if (end == std::string_view::npos) break;
    s.remove_prefix(end + 1);
  }
}

AccessVerdict refuse(unsigned status, std::string reason) { return {status, std::move(reason), false}; }

}  // namespace

void checkToken(const std::string& token) {
  if (token.size() < kMinToken || token.size() > kMaxToken)
    throw std::invalid_argument("--view-token: " + std::to_string(kMinToken) + " to " + std::to_string(kMaxToken) +
                                " characters (got " + std::to_string(token.size()) + ")");
  if (!std::all_of(token.begin(), token.end(), isTokenChar))
    throw std::invalid_argument("--view-token: only letters, digits and - . _ ~ (it goes in a URL and a cookie)");
}

std::string newToken() {
  unsigned char bytes[16];
  if (RAND_bytes(bytes, sizeof bytes) != 1) throw std::runtime_error("view: no random bytes for a token");
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (const unsigned char b : bytes) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

Access::Access(bool loopback, const std::string& given, const std::string& bound, std::uint16_t port, std::string token)
    : loopback_(loopback), port_(port), token_(std::move(token)) {
  const auto bracketed = [](const std::string& h) { return h.find(':') != std::string::npos ? "[" + h + "]" : h; };
  names_ = {"localhost", "127.0.0.1", "[::1]", lower(bracketed(given)), lower(bracketed(bound))};
  // Cookies are per host, not per port: each view's own name, so two views on one machine keep theirs.
  cookie_name_ = "ariadne_view_" + std::to_string(port);
}

std::string Access::cookie() const { return cookie_name_ + "=" + token_ + "; Path=/; HttpOnly; SameSite=Strict"; }

bool Access::hostAllowed(std::string_view host) const {
  const auto a = parseAuthority(host);
  if (!a) return false;
  // Off loopback users reach the view by any name (and through proxies on other ports): the
  // token, required there, is what keeps a rebound name out.
  if (!loopback_) return true;
  if (a->port != -1 && a->port != port_) return false;
  return std::find(names_.begin(), names_.end(), a->host) != names_.end();
}

bool Access::tokenGiven(const AccessRequest& r, bool& in_query) const {
  bool ok = false;
  const auto q = r.target.find('?');
  if (q != std::string_view::npos)
    eachPair(r.target.substr(q + 1), '&', [&](std::string_view name, std::string_view value) {
      if (name == "token" && sameSecret(value, token_)) ok = in_query = true;
    });
  for (const auto header : r.cookies)
    eachPair(header, ';', [&](std::string_view name, std::string_view value) {
      if (name == cookie_name_ && sameSecret(value, token_)) ok = true;
    });
  return ok;
}

AccessVerdict Access::check(const AccessRequest& r) const {
  if (!r.host || !hostAllowed(*r.host))
    return refuse(403, loopback_ ? "the view answers requests to its own loopback address only (Host: localhost, "
                                   "127.0.0.1 or [::1], with its port)\n"
                                 : "no valid Host header\n");
  if (r.upgrade && r.origin) {
    // The page that opens a stream must have been served by this view under this very Host.
    const std::string origin = lower(*r.origin);
    const auto a = origin.starts_with("http://") ? parseAuthority(std::string_view(origin).substr(7)) : std::nullopt;
    const auto h = parseAuthority(*r.host);
    const auto port = [](int p) { return p == -1 ? 80 : p; };
    if (!a || a->host != h->host || port(a->port) != port(h->port))
      return refuse(403, "a live stream opens only from the view's own pages (Origin: http://" + std::string(*r.host) +
                             ")\n");
  }
  if (token_.empty()) return {};
  bool in_query = false;
  if (!tokenGiven(r, in_query))
    return refuse(401, "this view needs its token: open the address the tool printed (http://HOST:PORT/?token=...)\n");
  AccessVerdict ok;
  ok.set_cookie = in_query;
  return ok;
}

}  // namespace ariadne::view
