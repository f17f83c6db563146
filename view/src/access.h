#pragma once
// Who may talk to the view (docs/view.md, "Who may open the view"). Bound to loopback, a request
// must name the view's own loopback host exactly, so a page elsewhere whose DNS name is rebound
// to 127.0.0.1 gets nothing. Off loopback anyone on the network could reach it, so every request
// also needs the view's token (query or cookie). A live stream must come from a page of the
// view's own origin, so another site open in the same browser cannot read it or drive the user.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ariadne::view {

// What of a request the check reads.
struct AccessRequest {
  std::optional<std::string_view> host, origin;  // nullopt: no such header
  bool upgrade = false;                          // a WebSocket upgrade
  std::string_view target;                       // "/path?query"
  std::vector<std::string_view> cookies;         // every Cookie header
};

struct AccessVerdict {
  unsigned status = 0;      // 0: answer it; otherwise 401 or 403
  std::string reason;       // the refusal's body
  bool set_cookie = false;  // a right token came in the query: give it to the browser as a cookie
};

// Throws std::invalid_argument naming --view-token when the token is unfit for a URL and a cookie.
void checkToken(const std::string& token);
// 16 random bytes as hex (OpenSSL's RAND_bytes); throws std::runtime_error when there are none.
std::string newToken();

class Access {
 public:
  Access() = default;
  // `given`: the host as --view named it; `bound`: the address it resolved to; `token`: "" for none.
  Access(bool loopback, const std::string& given, const std::string& bound, std::uint16_t port, std::string token);

  AccessVerdict check(const AccessRequest& r) const;
  const std::string& token() const noexcept { return token_; }
  // The Set-Cookie value that carries the token for the page's later requests.
  std::string cookie() const;

 private:
  bool hostAllowed(std::string_view host) const;
  bool tokenGiven(const AccessRequest& r, bool& in_query) const;

  bool loopback_ = true;
  std::vector<std::string> names_;  // the hosts a loopback view answers to, lower case
  std::uint16_t port_ = 0;
  std::string token_, cookie_name_;
};

}  // namespace ariadne::view
