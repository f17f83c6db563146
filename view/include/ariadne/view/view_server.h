#pragma once
// The visual aid's web server (Boost.Beast): pages and scripts built into the binary, JSON
// documents, and live WebSocket streams at screen rate. It runs on a thread of its own, never on
// the 1 kHz loop: what it shows it reads from snapshots the loop and the network thread publish.
// docs/view.md.
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ariadne::view {

// A file built into the binary (view/assets and Debian's three.js): its MIME type and bytes.
struct Asset {
  std::string_view type;
  std::string_view body;
};
// nullptr when no asset has that name ("client.html", "three.min.js", ...).
const Asset* findAsset(std::string_view name) noexcept;

// The address could not be resolved or bound.
struct ViewError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ViewServer {
 public:
  // A JSON document, made when asked for (view thread).
  using Document = std::function<std::string()>;
  // The next frame of a live stream. `cursor` is the connection's own state (0 at first): the
  // source may use it to send a large part (the channel) only when it changed since the last.
  using Frame = std::function<std::string(std::uint64_t& cursor)>;
  // A text message a page sent on a live stream.
  using Message = std::function<void(std::string_view)>;

  struct Counters {
    std::uint64_t requests = 0;  // HTTP requests answered
    std::uint64_t not_found = 0;
    std::uint64_t live_opened = 0;  // WebSocket streams opened
    std::uint64_t frames_sent = 0;
    std::uint64_t frames_skipped = 0;  // a page still busy with the last frame: freshest wins
    std::uint64_t messages = 0;        // messages the pages sent
    std::uint64_t refused = 0;  // a host or origin not the view's own (403), no token (401), too many connections
  };

  // Setup: binds HOST:PORT (PORT 0: any free port). `token`: what a request must carry (query
  // `token=` or the cookie the first page load sets); "" for none on loopback, a new random one
  // off loopback. Throws std::invalid_argument when the address is not HOST:PORT or the token is
  // unfit (--view-token), ViewError naming the address when it cannot be bound.
  explicit ViewServer(const std::string& address, const std::string& token = "");
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  // Routes, before start(). `page` serves a built-in asset; `/` is the first page added.
  void page(const std::string& path, const std::string& asset);
  void document(const std::string& path, Document make);
  void live(const std::string& path, double hz, Frame frame, Message on_message);

  void start();  // the server thread
  void stop();   // closes every connection and joins; also done by the destructor

  std::uint16_t port() const noexcept;
  std::string url() const;      // http://HOST:PORT/, and ?token=... when the view needs one
  std::string address() const;  // http://HOST:PORT/ alone: for reports, which must not carry the token
  bool needsToken() const noexcept;
  Counters counters() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ariadne::view
