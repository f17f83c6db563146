#include "ariadne/proto/udp_transport.h"

#include <poll.h>

#include <array>
#include <atomic>
#include <utility>  // Boost 1.74 Asio uses std::exchange without including it

#include <boost/asio.hpp>
#include <map>
#include <stdexcept>
#include <vector>

namespace ariadne::wire {

namespace asio = boost::asio;
using udp = asio::ip::udp;

namespace {

bool readable(int fd, double timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  timespec ts{};
  const double t = std::max(0.0, timeout_ms);
  ts.tv_sec = time_t(t / 1000);
  ts.tv_nsec = long((t - 1000.0 * double(ts.tv_sec)) * 1e6);
  return ppoll(&p, 1, &ts, nullptr) > 0;
}

class UdpServer final : public ServerTransport {
 public:
  UdpServer(const std::string& host, std::uint16_t port) {
    boost::system::error_code ec;
    const auto addr = asio::ip::make_address(host, ec);
    if (ec) throw std::runtime_error("not an IP address: '" + host + "'");
    socket_.open(addr.is_v6() ? udp::v6() : udp::v4());
    socket_.bind(udp::endpoint(addr, port), ec);
    if (ec) throw std::runtime_error("cannot bind " + host + ":" + std::to_string(port) + ": " + ec.message());
    socket_.non_blocking(true);
  }

  void receive(int timeout_ms, const std::function<void(std::span<const std::uint8_t>, PeerId)>& on) override {
    if (!readable(socket_.native_handle(), timeout_ms)) return;
    for (int taken = 0; taken < kMaxDrain; ++taken) {
      boost::system::error_code ec;
      udp::endpoint from;
      const std::size_t n = socket_.receive_from(asio::buffer(rx_), from, 0, ec);
      if (ec == asio::error::would_block || ec == asio::error::try_again) return;
      if (ec == asio::error::message_size) {
        oversized_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      if (ec) return;
      on(std::span<const std::uint8_t>(rx_.data(), n), idOf(from));
    }
  }

  void send(PeerId peer, Stream, std::span<const std::uint8_t> d) override {
    if (peer == 0 || peer > peers_.size()) return;
    boost::system::error_code ec;
    socket_.send_to(asio::buffer(d.data(), d.size()), peers_[peer - 1], 0, ec);
  }

  std::string peerName(PeerId peer) const override {
    if (peer == 0 || peer > peers_.size()) return "?";
    const auto& e = peers_[peer - 1];
    return e.address().to_string() + ":" + std::to_string(e.port());
  }
  std::string describe() const override {
    const auto e = socket_.local_endpoint();
    return e.address().to_string() + ":" + std::to_string(e.port());
  }
  std::uint64_t oversized() const noexcept override { return oversized_.load(std::memory_order_relaxed); }
  std::uint16_t port() const { return socket_.local_endpoint().port(); }

 private:
  PeerId idOf(const udp::endpoint& e) {
    auto it = ids_.find(e);
    if (it != ids_.end()) return it->second;
    if (peers_.size() >= kMaxPeers) return 0;  // a flood of spoofed sources cannot grow the table
    peers_.push_back(e);
    return ids_[e] = peers_.size();
  }

  static constexpr std::size_t kMaxPeers = 1u << 16;
  asio::io_context io_;
  udp::socket socket_{io_};
  std::array<std::uint8_t, 65536> rx_{};
  std::map<udp::endpoint, PeerId> ids_;
  std::vector<udp::endpoint> peers_;
  std::atomic<std::uint64_t> oversized_{0};
};

class UdpClient final : public ClientTransport {
 public:
  UdpClient(const std::string& host, std::uint16_t port) : name_(host + ":" + std::to_string(port)) {
    boost::system::error_code ec;
    udp::resolver resolver(io_);
    const auto found = resolver.resolve(host, std::to_string(port), ec);
    if (ec || found.empty()) throw std::runtime_error("cannot resolve " + name_ + ": " + ec.message());
    const udp::endpoint server = *found.begin();
    socket_.open(server.protocol());
    socket_.connect(server, ec);
    if (ec) throw std::runtime_error("cannot reach " + name_ + ": " + ec.message());
    socket_.non_blocking(true);
  }
  bool wait(double timeout_ms) override { return readable(socket_.native_handle(), timeout_ms); }
  std::size_t receive(std::span<std::uint8_t> buf) override {
    boost::system::error_code ec;
    const std::size_t n = socket_.receive(asio::buffer(buf.data(), buf.size()), 0, ec);
    return ec ? 0 : n;
  }
  void send(Stream, std::span<const std::uint8_t> d) override {
    boost::system::error_code ec;
    socket_.send(asio::buffer(d.data(), d.size()), 0, ec);
  }
  std::string describe() const override { return name_; }

 private:
  std::string name_;
  asio::io_context io_;
  udp::socket socket_{io_};
};

}  // namespace

std::unique_ptr<ServerTransport> makeUdpServer(const std::string& host, std::uint16_t port) {
  return std::make_unique<UdpServer>(host, port);
}
std::uint16_t udpPort(const ServerTransport& t) {
  const auto* u = dynamic_cast<const UdpServer*>(&t);
  return u ? u->port() : 0;
}
std::unique_ptr<ClientTransport> makeUdpClient(const std::string& host, std::uint16_t port) {
  return std::make_unique<UdpClient>(host, port);
}

}  // namespace ariadne::wire
