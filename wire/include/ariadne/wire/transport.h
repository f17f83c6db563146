#pragma once
// How datagrams of the protocol travel: one interface per side, so that the server and the
// client are written once for every transport (UDP, Cyclone DDS). A transport moves
// opaque, already sealed datagrams; it neither parses nor authenticates them. Each datagram names
// its stream, which a transport may map to its own quality of service (DDS: best-effort poses,
// reliable channel updates). Network threads only.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

namespace ariadne::wire {

// The transports there are; the command lines spell them "udp" and "dds".
enum class TransportKind : std::uint8_t { Udp, Dds };
// Setup: "udp" or "dds"; throws std::invalid_argument naming the option for anything else.
TransportKind transportKindOf(const std::string& name);
const char* toString(TransportKind k) noexcept;

// Where a transport connects or listens: UDP by host and port, DDS by scene name and domain.
struct TransportConfig {
  TransportKind kind = TransportKind::Udp;
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;  // UDP; a server binds any free port for 0
  std::string scene_name;  // DDS: the topics are the scene's (docs/transports.md)
  int dds_domain = 0;
};

// What a datagram fate decorator (netsim) did to the traffic it carried, both ways together.
struct ImpairCounters {
  std::uint64_t passed = 0;       // delivered (a duplicate counts once more)
  std::uint64_t lost = 0;         // lost at random
  std::uint64_t outage_lost = 0;  // lost in an outage
  std::uint64_t duplicated = 0;
  std::uint64_t reordered = 0;
  std::uint64_t corrupted = 0;
};

// A transport's own figures, for reports: a decorator forwards its inner transport's and adds
// its own, so nobody needs to know what is wrapped in what.
struct TransportStats {
  std::uint64_t oversized = 0;        // datagrams the transport refused (larger than its buffer, ...)
  std::uint64_t deadline_misses = 0;  // DDS: the incoming pose stream missed its deadline
  ImpairCounters impaired;            // all zero without an impairment in front
};

enum class Stream : std::uint8_t {
  Control,  // hello, welcome, refused, requests, stats, bye
  Pose,     // poses and their answers: the newest matters, a lost one is replaced 4 ms later
  Channel,  // channel-window chunks: every chunk of a window matters
};

using PeerId = std::uint64_t;  // a transport's handle for one remote client

class ServerTransport {
 public:
  virtual ~ServerTransport() = default;
  // Waits up to timeout_ms for traffic, then hands the waiting datagrams to `on`: at most
  // kMaxDrain per call, so a flood cannot keep the caller from its other duties.
  static constexpr int kMaxDrain = 256;
  virtual void receive(int timeout_ms, const std::function<void(std::span<const std::uint8_t>, PeerId)>& on) = 0;
  virtual void send(PeerId peer, Stream stream, std::span<const std::uint8_t> datagram) = 0;
  virtual std::string peerName(PeerId peer) const = 0;  // for logs
  virtual std::string describe() const = 0;             // e.g. "127.0.0.1:7700"
  // What send() may have queued goes out now (UDP batches sends within a receive()).
  virtual void flush() {}
  // A source the transport has kept nothing for is handed over under a passing id, valid for
  // answers while a few thousand other unknown datagrams come in (UDP: a fixed ring), so that
  // unauthenticated traffic costs no memory. adopt() makes a source lasting once it has a
  // session and returns its lasting id (the same id where every id lasts); forget() ends it.
  virtual PeerId adopt(PeerId peer) { return peer; }
  // The session of `peer` ended: drop what the transport keeps for it (DDS: its instances).
  virtual void forget(PeerId peer) {}
  // Datagrams the transport itself refused (larger than its buffer, ...), counted as oversized.
  virtual std::uint64_t oversized() const noexcept { return 0; }
  virtual TransportStats stats() const { return {oversized(), 0, {}}; }
  virtual std::uint16_t port() const noexcept { return 0; }  // the bound UDP port; 0 for DDS
};

class ClientTransport {
 public:
  virtual ~ClientTransport() = default;
  // True when a datagram is waiting, after up to timeout_ms.
  virtual bool wait(double timeout_ms) = 0;
  // The next waiting datagram into buf; 0 when none is waiting.
  virtual std::size_t receive(std::span<std::uint8_t> buf) = 0;
  virtual void send(Stream stream, std::span<const std::uint8_t> datagram) = 0;
  virtual std::string describe() const = 0;
  // Waits up to timeout_ms until a server can hear this side (DDS: discovery has matched a
  // server's reader; UDP: at once). False when none did: datagrams sent now may be lost.
  virtual bool ready(double timeout_ms) { return true; }
  virtual TransportStats stats() const { return {}; }
};

// Many client sessions from one process behind one wait: the link test's load. Member i is what
// one ClientTransport would be (over UDP its own socket and port, over DDS its own client key).
class ClientGroup {
 public:
  virtual ~ClientGroup() = default;
  virtual std::size_t size() const = 0;
  // Waits up to timeout_ms for any member's datagram, then hands the waiting ones to
  // on(member, bytes): at most kMaxDrain per call.
  static constexpr int kMaxDrain = 1024;
  virtual void receive(double timeout_ms,
                       const std::function<void(std::size_t, std::span<const std::uint8_t>)>& on) = 0;
  virtual void send(std::size_t member, Stream stream, std::span<const std::uint8_t> datagram) = 0;
  virtual std::string describe() const = 0;
  virtual bool ready(double timeout_ms) { return true; }
  virtual TransportStats stats() const { return {}; }
};

// Setup: the transport the configuration names (throws std::runtime_error naming the address or
// Cyclone's reason; std::invalid_argument for DDS without a scene name). Unimpaired: netsim's
// factories put the impairment in front.
std::unique_ptr<ServerTransport> makeServerTransport(const TransportConfig& c);
std::unique_ptr<ClientTransport> makeClientTransport(const TransportConfig& c);
std::unique_ptr<ClientGroup> makeClientGroup(const TransportConfig& c, std::size_t members);

}  // namespace ariadne::wire
