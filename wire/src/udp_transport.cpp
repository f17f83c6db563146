#include "ariadne/wire/udp_transport.h"

#include <netdb.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <array>
#include <atomic>
#include <utility>  // Boost 1.74 Asio uses std::exchange without including it

#include <boost/asio.hpp>
#include <cmath>
#include <map>
#include <unordered_map>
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

// One socket for every session. Datagrams come in and go out in batches (recvmmsg, sendmmsg):
// under load one system call carries up to kBatch of them; alone, each goes at once.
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
    // Room for bursts from many sessions at once (the kernel caps it at net.core.rmem_max).
    socket_.set_option(asio::socket_base::receive_buffer_size(8 << 20), ec);
    socket_.set_option(asio::socket_base::send_buffer_size(8 << 20), ec);
    for (std::size_t k = 0; k < kBatch; ++k) {
      in_iov_[k] = {in_buf_[k].data(), in_buf_[k].size()};
      in_[k].msg_hdr.msg_iov = &in_iov_[k];
      in_[k].msg_hdr.msg_iovlen = 1;
    }
  }

  void receive(int timeout_ms, const std::function<void(std::span<const std::uint8_t>, PeerId)>& on) override {
    flush();
    if (!readable(socket_.native_handle(), timeout_ms)) return;
    for (int taken = 0; taken < kMaxDrain;) {
      for (std::size_t k = 0; k < kBatch; ++k) {
        in_[k].msg_hdr.msg_name = &in_from_[k];
        in_[k].msg_hdr.msg_namelen = sizeof(sockaddr_storage);
        in_[k].msg_hdr.msg_flags = 0;
      }
      const int n = recvmmsg(socket_.native_handle(), in_.data(), unsigned(std::min<int>(kBatch, kMaxDrain - taken)),
                             MSG_DONTWAIT, nullptr);
      if (n <= 0) break;
      for (int k = 0; k < n; ++k) {
        if (in_[std::size_t(k)].msg_hdr.msg_flags & MSG_TRUNC) {
          oversized_.fetch_add(1, std::memory_order_relaxed);
          continue;
        }
        on(std::span<const std::uint8_t>(in_buf_[std::size_t(k)].data(), in_[std::size_t(k)].msg_len),
           idOf(in_from_[std::size_t(k)], in_[std::size_t(k)].msg_hdr.msg_namelen));
      }
      taken += n;
      flush();
      if (n < int(kBatch)) break;
    }
    flush();
  }

  void send(PeerId peer, Stream, std::span<const std::uint8_t> d) override {
    const udp::endpoint* found = endpointOf(peer);
    if (!found || d.size() > kSlot) return;
    const udp::endpoint to = *found;  // copied: the flush below may not keep the table as it is
    if (out_count_ == kBatch) flush();
    const std::size_t k = out_count_++;
    std::copy(d.begin(), d.end(), out_buf_[k].begin());
    std::memcpy(&out_to_[k], to.data(), to.size());
    out_iov_[k] = {out_buf_[k].data(), d.size()};
    out_[k] = {};
    out_[k].msg_hdr.msg_name = &out_to_[k];
    out_[k].msg_hdr.msg_namelen = socklen_t(to.size());
    out_[k].msg_hdr.msg_iov = &out_iov_[k];
    out_[k].msg_hdr.msg_iovlen = 1;
  }

  // What send() queued goes out now.
  void flush() override {
    std::size_t done = 0;
    while (done < out_count_) {
      const int n = sendmmsg(socket_.native_handle(), out_.data() + done, unsigned(out_count_ - done), MSG_DONTWAIT);
      if (n <= 0) break;  // a full buffer: a datagram lost, as the network would lose it
      done += std::size_t(n);
    }
    out_count_ = 0;
  }

  std::string peerName(PeerId peer) const override {
    const udp::endpoint* e = endpointOf(peer);
    if (!e) return "?";
    return e->address().to_string() + ":" + std::to_string(e->port());
  }
  PeerId adopt(PeerId peer) override {
    if (!(peer & kPassing)) return peer;
    const udp::endpoint* e = endpointOf(peer);
    if (!e) return 0;
    const udp::endpoint copy = *e;
    if (auto it = exact_.find(copy); it != exact_.end()) return it->second;
    if (lasting_.size() >= kMaxLasting) return 0;
    const PeerId id = next_id_++;
    lasting_.emplace(id, copy);
    exact_.emplace(copy, id);
    ids_.try_emplace(sourceOf(copy), id);
    return id;
  }
  void forget(PeerId peer) override {
    const auto it = lasting_.find(peer);
    if (it == lasting_.end()) return;
    if (auto f = ids_.find(sourceOf(it->second)); f != ids_.end() && f->second == peer) ids_.erase(f);
    exact_.erase(it->second);
    lasting_.erase(it);
  }
  std::string describe() const override {
    const auto e = socket_.local_endpoint();
    return e.address().to_string() + ":" + std::to_string(e.port());
  }
  std::uint64_t oversized() const noexcept override { return oversized_.load(std::memory_order_relaxed); }
  std::uint16_t port() const noexcept override {
    boost::system::error_code ec;
    const auto e = socket_.local_endpoint(ec);
    return ec ? 0 : e.port();
  }

 private:
  // A source address as a hash key: family, port and address bytes.
  struct Source {
    std::uint64_t hi = 0, lo = 0;
    bool operator==(const Source&) const = default;
  };
  struct SourceHash {
    std::size_t operator()(const Source& k) const noexcept { return std::size_t(k.hi * 0x9E3779B97F4A7C15ull ^ k.lo); }
  };
  static Source sourceOf(const udp::endpoint& e) {
    sockaddr_storage ss{};
    std::memcpy(&ss, e.data(), e.size());
    return sourceOf(ss);
  }
  static Source sourceOf(const sockaddr_storage& from) {
    Source k;
    if (from.ss_family == AF_INET) {
      const auto& a = reinterpret_cast<const sockaddr_in&>(from);
      k.lo = (std::uint64_t(a.sin_addr.s_addr) << 16) | a.sin_port;
      k.hi = AF_INET;
    } else {
      const auto& a = reinterpret_cast<const sockaddr_in6&>(from);
      std::memcpy(&k.hi, a.sin6_addr.s6_addr, 8);
      std::memcpy(&k.lo, a.sin6_addr.s6_addr + 8, 8);
      k.hi ^= std::uint64_t(a.sin6_port) << 48;  // collisions only cost a lookup miss, never a wrong peer:
      k.lo ^= std::uint64_t(a.sin6_scope_id);    // the table maps to the exact endpoint below
    }
    return k;
  }
  // A source with a session has its lasting id; any other gets a passing one, a slot of the
  // ring below that the next kRing unknown datagrams reuse: nothing grows for them.
  PeerId idOf(const sockaddr_storage& from, socklen_t len) {
    udp::endpoint e;
    if (len > e.capacity()) return 0;
    if (!lasting_.empty()) {
      const Source k = sourceOf(from);
      if (auto it = ids_.find(k); it != ids_.end()) {
        const auto& known = lasting_.at(it->second);
        if (known.size() == len && std::memcmp(known.data(), &from, len) == 0) return it->second;
      }
    }
    std::memcpy(e.data(), &from, len);
    e.resize(len);
    if (!lasting_.empty())
      if (auto it = exact_.find(e); it != exact_.end()) return it->second;  // a rare hash collision
    const std::uint64_t n = passing_next_++;
    const PeerId id = kPassing | (n & ~kPassing);  // the slot in the low bits, its round above
    ring_[n % kRing] = {id, e};
    return id;
  }
  const udp::endpoint* endpointOf(PeerId peer) const {
    if (peer & kPassing) {
      const auto& slot = ring_[(peer & (kRing - 1))];
      return slot.first == peer ? &slot.second : nullptr;
    }
    const auto it = lasting_.find(peer);
    return it == lasting_.end() ? nullptr : &it->second;
  }

  static constexpr PeerId kPassing = 1ull << 63;
  static constexpr std::size_t kRing = 4096;  // a power of two
  static constexpr std::size_t kMaxLasting = 1u << 16;
  static constexpr std::size_t kBatch = 64;
  static constexpr std::size_t kSlot = 2048;  // larger than any datagram of the protocol (kMaxDatagram)
  asio::io_context io_;
  udp::socket socket_{io_};
  std::array<mmsghdr, kBatch> in_{}, out_{};
  std::array<iovec, kBatch> in_iov_{}, out_iov_{};
  std::array<sockaddr_storage, kBatch> in_from_{}, out_to_{};
  std::array<std::array<std::uint8_t, kSlot>, kBatch> in_buf_{}, out_buf_{};
  std::size_t out_count_ = 0;
  std::unordered_map<Source, PeerId, SourceHash> ids_;  // the fast path, lasting sources only
  std::map<udp::endpoint, PeerId> exact_;               // every lasting source, exactly
  std::unordered_map<PeerId, udp::endpoint> lasting_;
  PeerId next_id_ = 1;
  std::array<std::pair<PeerId, udp::endpoint>, kRing> ring_{};
  std::uint64_t passing_next_ = 0;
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

// N connected sockets, one per member, behind one epoll set: each member has its own port, as N
// client machines would.
class UdpGroup final : public ClientGroup {
 public:
  UdpGroup(const std::string& host, std::uint16_t port, std::size_t n) : name_(host + ":" + std::to_string(port)) {
    addrinfo hints{};
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* found = nullptr;
    if (getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found) != 0 || !found)
      throw std::runtime_error("cannot resolve " + name_);
    std::unique_ptr<addrinfo, void (*)(addrinfo*)> guard(found, freeaddrinfo);
    rlimit lim{};  // every member holds a descriptor
    if (getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur < n + 64 && lim.rlim_cur < lim.rlim_max) {
      lim.rlim_cur = std::min<rlim_t>(lim.rlim_max, rlim_t(n + 64));
      setrlimit(RLIMIT_NOFILE, &lim);
    }
    epoll_ = epoll_create1(EPOLL_CLOEXEC);
    if (epoll_ < 0) throw std::runtime_error(std::string("epoll_create1: ") + std::strerror(errno));
    for (std::size_t i = 0; i < n; ++i) {
      const int fd = socket(found->ai_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
      if (fd < 0)
        throw std::runtime_error("socket for member " + std::to_string(i) + " of " + std::to_string(n) + ": " +
                                 std::strerror(errno));
      fds_.push_back(fd);
      if (::connect(fd, found->ai_addr, found->ai_addrlen) != 0)
        throw std::runtime_error("cannot reach " + name_ + ": " + std::strerror(errno));
      epoll_event ev{};
      ev.events = EPOLLIN;
      ev.data.u64 = i;
      if (epoll_ctl(epoll_, EPOLL_CTL_ADD, fd, &ev) != 0)
        throw std::runtime_error(std::string("epoll_ctl: ") + std::strerror(errno));
    }
    events_.resize(std::min<std::size_t>(n, 1024));
    for (std::size_t k = 0; k < kPerMember; ++k) {
      iov_[k] = {bufs_[k].data(), bufs_[k].size()};
      msgs_[k].msg_hdr.msg_iov = &iov_[k];
      msgs_[k].msg_hdr.msg_iovlen = 1;
    }
  }
  ~UdpGroup() override {
    for (int fd : fds_) ::close(fd);
    if (epoll_ >= 0) ::close(epoll_);
  }
  std::size_t size() const override { return fds_.size(); }
  void receive(double timeout_ms, const std::function<void(std::size_t, std::span<const std::uint8_t>)>& on) override {
    const double t = std::max(0.0, timeout_ms);
    timespec ts{time_t(t / 1000), long(std::fmod(t, 1000.0) * 1e6)};
    int n = epoll_pwait2(epoll_, events_.data(), int(events_.size()), &ts, nullptr);
    if (n < 0 && errno == ENOSYS) n = epoll_wait(epoll_, events_.data(), int(events_.size()), int(std::ceil(t)));
    // Every ready member drained in one call each (recvmmsg): a short count says it is empty,
    // so no call is spent learning that.
    int taken = 0;
    for (int k = 0; k < n && taken < kMaxDrain; ++k) {
      const std::size_t m = events_[std::size_t(k)].data.u64;
      const int got = recvmmsg(fds_[m], msgs_.data(), unsigned(kPerMember), MSG_DONTWAIT, nullptr);
      for (int i = 0; i < got; ++i)
        on(m, std::span<const std::uint8_t>(bufs_[std::size_t(i)].data(), msgs_[std::size_t(i)].msg_len));
      taken += std::max(got, 0);
    }
  }
  void send(std::size_t member, Stream, std::span<const std::uint8_t> d) override {
    if (member < fds_.size()) (void)::send(fds_[member], d.data(), d.size(), 0);
  }
  std::string describe() const override { return name_; }

 private:
  std::string name_;
  int epoll_ = -1;
  std::vector<int> fds_;
  std::vector<epoll_event> events_;
  static constexpr std::size_t kPerMember = 8;
  std::array<std::array<std::uint8_t, 2048>, kPerMember> bufs_{};
  std::array<iovec, kPerMember> iov_{};
  std::array<mmsghdr, kPerMember> msgs_{};
};

}  // namespace

std::unique_ptr<ClientGroup> makeUdpClientGroup(const std::string& host, std::uint16_t port, std::size_t n) {
  return std::make_unique<UdpGroup>(host, port, n);
}

std::unique_ptr<ServerTransport> makeUdpServer(const std::string& host, std::uint16_t port) {
  return std::make_unique<UdpServer>(host, port);
}
std::unique_ptr<ClientTransport> makeUdpClient(const std::string& host, std::uint16_t port) {
  return std::make_unique<UdpClient>(host, port);
}

}  // namespace ariadne::wire
