#include "ariadne/view/view_server.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <map>
#include <optional>
#include <thread>

#include "access.h"
#include "ariadne/common/address.h"

namespace ariadne::view {

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

struct Route {
  enum class Kind { Page, Document, Live } kind = Kind::Page;
  const Asset* asset = nullptr;
  ViewServer::Document make;
  double hz = 60;
  ViewServer::Frame frame;
  ViewServer::Message on_message;
};

// Bounds on what a browser may send: the pages send a few hundred bytes at a time.
constexpr std::size_t kMaxMessage = 16 * 1024;  // one WebSocket message
constexpr std::uint32_t kMaxHeader = 8 * 1024;  // an HTTP request's header
constexpr std::size_t kMaxConnections = 64;     // beyond this a new connection is closed at once

struct Stats {
  std::atomic<std::uint64_t> requests{0}, not_found{0}, live_opened{0}, frames_sent{0}, frames_skipped{0}, messages{0},
      refused{0};
};

// Every connection, so that stop() can close them (the io thread only).
struct Connection {
  virtual ~Connection() = default;
  virtual void close() = 0;
};
using Registry = std::vector<std::weak_ptr<Connection>>;

void enrol(Registry& r, const std::shared_ptr<Connection>& c) {
  std::erase_if(r, [](const auto& w) { return w.expired(); });
  r.push_back(c);
}

std::string pathOf(std::string_view target) {
  const auto q = target.find('?');
  return std::string(target.substr(0, q));
}

AccessRequest accessOf(const http::request<http::string_body>& req) {
  const auto view = [](beast::string_view v) { return std::string_view(v.data(), v.size()); };
  AccessRequest r;
  if (req.count(http::field::host) == 1) r.host = view(req[http::field::host]);  // two Hosts: none
  if (const auto n = req.count(http::field::origin); n > 0)                      // two Origins: one never matches
    r.origin = n == 1 ? view(req[http::field::origin]) : std::string_view();
  r.upgrade = websocket::is_upgrade(req);
  r.target = view(req.target());
  for (auto [c, end] = req.equal_range(http::field::cookie); c != end; ++c) r.cookies.push_back(view(c->value()));
  return r;
}

// One page's live stream: a frame every 1/hz s, skipped while the page has not taken the last
// one (the freshest frame wins over a queue), and the page's messages handed on.
class LiveSession : public Connection, public std::enable_shared_from_this<LiveSession> {
 public:
  void close() override {
    closed_ = true;
    timer_.cancel();
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }
  LiveSession(tcp::socket&& s, const Route& r, Stats& st)
      : ws_(std::move(s)), timer_(ws_.get_executor()), route_(r), stats_(st) {}

  void accept(http::request<http::string_body> req) {
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(kMaxMessage);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      ++self->stats_.live_opened;
      self->read();
      self->tick();
    });
  }

 private:
  void read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->closed_ = true;
        self->timer_.cancel();
        return;
      }
      ++self->stats_.messages;
      if (self->route_.on_message) {
        try {
          self->route_.on_message(beast::buffers_to_string(self->in_.data()));
        } catch (const std::exception& e) {
          spdlog::warn("view: a page's message was not taken: {}", e.what());
        }
      }
      self->in_.consume(self->in_.size());
      self->read();
    });
  }

  void tick() {
    timer_.expires_after(std::chrono::microseconds(std::int64_t(1e6 / route_.hz)));
    timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || self->closed_) return;
      self->send();
      self->tick();
    });
  }

  void send() {
    if (writing_) {
      ++stats_.frames_skipped;
      return;
    }
    try {
      out_ = route_.frame(cursor_);
    } catch (const std::exception& e) {
      spdlog::warn("view: no frame: {}", e.what());
      return;
    }
    if (out_.empty()) return;
    writing_ = true;
    ws_.text(true);
    ws_.async_write(net::buffer(out_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->writing_ = false;
      if (ec) {
        self->closed_ = true;
        return;
      }
      ++self->stats_.frames_sent;
    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  net::steady_timer timer_;
  const Route& route_;
  Stats& stats_;
  beast::flat_buffer in_{kMaxMessage};
  std::string out_;
  std::uint64_t cursor_ = 0;
  bool writing_ = false, closed_ = false;
};

// One browser connection: HTTP/1.1 keep-alive requests, or an upgrade to a live stream.
class HttpSession : public Connection, public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& s, const std::map<std::string, Route>& routes, Stats& st, Registry& reg, const Access& a)
      : stream_(std::move(s)), routes_(routes), stats_(st), registry_(reg), access_(a) {}
  void close() override {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.socket().close(ignored);
  }

  void read() {
    parser_.emplace();
    parser_->header_limit(kMaxHeader);
    parser_->body_limit(kMaxMessage);  // GET and HEAD carry none; a POST is answered 405
    stream_.expires_after(std::chrono::seconds(60));
    http::async_read(stream_, buf_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      self->req_ = self->parser_->release();
      self->answer();
    });
  }

 private:
  void answer() {
    const std::string path = pathOf(std::string_view(req_.target().data(), req_.target().size()));
    const auto it = routes_.find(path);
    const AccessVerdict verdict = access_.check(accessOf(req_));
    const bool allowed = verdict.status == 0;
    if (allowed && websocket::is_upgrade(req_)) {
      if (it != routes_.end() && it->second.kind == Route::Kind::Live) {
        auto live = std::make_shared<LiveSession>(stream_.release_socket(), it->second, stats_);
        enrol(registry_, live);
        live->accept(std::move(req_));
        return;
      }
    }
    auto res = std::make_shared<http::response<http::string_body>>();
    res->version(req_.version());
    res->keep_alive(req_.keep_alive());
    res->set(http::field::server, "ariadne-view");
    res->set("Referrer-Policy", "no-referrer");  // an address with the token stays here
    ++stats_.requests;
    if (!allowed) {
      ++stats_.refused;
      res->result(http::status(verdict.status));
      res->set(http::field::content_type, "text/plain");
      res->body() = verdict.reason;
    } else if (req_.method() != http::verb::get && req_.method() != http::verb::head) {
      res->result(http::status::method_not_allowed);
      res->set(http::field::content_type, "text/plain");
      res->body() = "only GET\n";
    } else if (it == routes_.end() || it->second.kind == Route::Kind::Live) {
      ++stats_.not_found;
      res->result(http::status::not_found);
      res->set(http::field::content_type, "text/plain");
      res->body() = "no such page: " + path + "\n";
    } else if (it->second.kind == Route::Kind::Page) {
      res->result(http::status::ok);
      res->set(http::field::content_type, std::string(it->second.asset->type));
      res->set(http::field::cache_control, "no-cache");
      res->body() = std::string(it->second.asset->body);
    } else {
      try {
        res->body() = it->second.make();
        res->result(http::status::ok);
        res->set(http::field::content_type, "application/json");
        res->set(http::field::cache_control, "no-store");
      } catch (const std::exception& e) {
        res->result(http::status::internal_server_error);
        res->set(http::field::content_type, "text/plain");
        res->body() = std::string(e.what()) + "\n";
      }
    }
    if (verdict.set_cookie) res->set(http::field::set_cookie, access_.cookie());
    if (req_.method() == http::verb::head) {
      res->content_length(res->body().size());
      res->body().clear();
    } else {
      res->prepare_payload();
    }
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
      if (ec) return;
      if (res->need_eof()) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->read();
    });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
  http::request<http::string_body> req_;
  const std::map<std::string, Route>& routes_;
  Stats& stats_;
  Registry& registry_;
  const Access& access_;
};

}  // namespace

struct ViewServer::Impl {
  net::io_context io{1};
  tcp::acceptor acceptor{io};
  std::string host;
  std::uint16_t port = 0;
  std::map<std::string, Route> routes;
  std::string root;
  Stats stats;
  Access access;
  Registry connections;
  net::steady_timer backoff{io};
  std::thread thread;
  bool started = false;

  void accept() {
    acceptor.async_accept(net::make_strand(io), [this](beast::error_code ec, tcp::socket s) {
      if (!acceptor.is_open()) return;
      if (ec) {
        // Out of descriptors, say: try again in a while rather than spin.
        spdlog::warn("view: accept: {}", ec.message());
        backoff.expires_after(std::chrono::milliseconds(200));
        backoff.async_wait([this](beast::error_code e) {
          if (!e) accept();
        });
        return;
      }
      std::erase_if(connections, [](const auto& w) { return w.expired(); });
      if (connections.size() >= kMaxConnections) {
        ++stats.refused;
        beast::error_code ignored;
        s.close(ignored);
      } else {
        auto http = std::make_shared<HttpSession>(std::move(s), routes, stats, connections, access);
        enrol(connections, http);
        http->read();
      }
      accept();
    });
  }
};

ViewServer::ViewServer(const std::string& address, const std::string& token) : impl_(std::make_unique<Impl>()) {
  const auto hp = splitHostPort("--view", address, true);  // std::invalid_argument: not HOST:PORT
  if (!token.empty()) checkToken(token);
  Impl& I = *impl_;
  I.host = hp.first;
  beast::error_code ec;
  tcp::resolver resolver(I.io);
  const auto found = resolver.resolve(hp.first, std::to_string(hp.second), tcp::resolver::numeric_service, ec);
  if (ec || found.empty()) throw ViewError("--view " + address + ": cannot resolve " + hp.first + ": " + ec.message());
  const tcp::endpoint ep = found.begin()->endpoint();
  I.acceptor.open(ep.protocol(), ec);
  if (!ec) I.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) I.acceptor.bind(ep, ec);
  if (!ec) I.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw ViewError("--view " + address + ": cannot listen: " + ec.message());
  I.port = I.acceptor.local_endpoint().port();
  const bool loopback = ep.address().is_loopback();
  // Off loopback anyone on the network reaches the view: never without a token.
  std::string secret = token;
  try {
    if (secret.empty() && !loopback) secret = newToken();
  } catch (const std::runtime_error& e) {
    throw ViewError("--view " + address + ": " + e.what());
  }
  I.access = Access(loopback, hp.first, ep.address().to_string(), I.port, secret);
  if (!loopback) spdlog::info("view on {}: not a loopback address: open it with its token: {}", address, url());
}

ViewServer::~ViewServer() { stop(); }

void ViewServer::page(const std::string& path, const std::string& asset) {
  const Asset* a = findAsset(asset);
  if (!a) throw std::logic_error("view: no built-in asset " + asset);
  Route r;
  r.kind = Route::Kind::Page;
  r.asset = a;
  impl_->routes[path] = std::move(r);
  if (impl_->root.empty()) {
    impl_->root = path;
    impl_->routes["/"] = impl_->routes[path];
  }
}

void ViewServer::document(const std::string& path, Document make) {
  Route r;
  r.kind = Route::Kind::Document;
  r.make = std::move(make);
  impl_->routes[path] = std::move(r);
}

void ViewServer::live(const std::string& path, double hz, Frame frame, Message on_message) {
  if (!(hz > 0 && hz <= 1000)) throw std::invalid_argument("view: live rate must be in (0, 1000] Hz");
  Route r;
  r.kind = Route::Kind::Live;
  r.hz = hz;
  r.frame = std::move(frame);
  r.on_message = std::move(on_message);
  impl_->routes[path] = std::move(r);
}

void ViewServer::start() {
  if (impl_->started) return;
  impl_->started = true;
  impl_->accept();
  impl_->thread = std::thread([this] {
    // Never real-time: a thread inherits its creator's policy, and the haptic client starts the
    // view from its SCHED_FIFO loop thread. A page must not compete with the 1 kHz loop.
    sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
    // A handler that throws (out of memory, say) must not end the view for the rest of the run.
    for (;;) {
      try {
        impl_->io.run();
        return;
      } catch (const std::exception& e) {
        spdlog::error("view: a handler failed: {}", e.what());
      }
    }
  });
}

void ViewServer::stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  net::post(impl_->io, [this] {
    beast::error_code ignored;
    impl_->acceptor.close(ignored);
    impl_->backoff.cancel();
    for (auto& w : impl_->connections)
      if (auto c = w.lock()) c->close();
    impl_->io.stop();
  });
  impl_->thread.join();
  // The handlers the closes aborted, run now while everything they refer to is alive.
  impl_->io.restart();
  try {
    impl_->io.poll();
  } catch (const std::exception&) {
  }
  impl_->connections.clear();
}

std::uint16_t ViewServer::port() const noexcept { return impl_->port; }

std::string ViewServer::address() const {
  const bool v6 = impl_->host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + impl_->host + "]" : impl_->host) + ":" + std::to_string(impl_->port) + "/";
}

std::string ViewServer::url() const {
  const std::string& t = impl_->access.token();
  return t.empty() ? address() : address() + "?token=" + t;
}

bool ViewServer::needsToken() const noexcept { return !impl_->access.token().empty(); }

ViewServer::Counters ViewServer::counters() const noexcept {
  const Stats& s = impl_->stats;
  return {s.requests.load(),       s.not_found.load(), s.live_opened.load(), s.frames_sent.load(),
          s.frames_skipped.load(), s.messages.load(),  s.refused.load()};
}

}  // namespace ariadne::view
