#pragma once
// A bad network in user space (no kernel netem needed): a decorator around either
// side of either transport that, from a seed, loses, delays, jitters, reorders, duplicates and
// corrupts datagrams, each way on its own, and can cut the link for a while (an outage). The
// server, the client and the link test take it with the same options (--loss, --delay-ms, ...);
// neither side's code changes. Network threads only, like the transports it wraps: it allocates
// per datagram and is never called from the 1 kHz loop.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ariadne/wire/transport.h"

namespace CLI {
class App;
}

namespace ariadne::netsim {

using wire::ClientGroup;
using wire::ClientTransport;
using wire::ImpairCounters;
using wire::ServerTransport;

struct Outage {
  double start_s = 0;     // since the transport was wrapped
  double duration_s = 0;  // every datagram, both ways, is lost meanwhile
};

struct Impairment {
  double loss = 0;       // probability that a datagram is lost
  double delay_ms = 0;   // added one-way delay
  double jitter_ms = 0;  // the delay varies uniformly within ±jitter_ms (never below 0)
  double reorder = 0;    // probability that a datagram is held back until the next one has passed
  double duplicate = 0;  // probability that a datagram arrives twice
  double corrupt = 0;    // probability that one bit of a datagram is flipped
  std::vector<Outage> outages;
  std::uint64_t seed = 1;

  bool any() const noexcept;
  // Setup: throws std::invalid_argument naming the option that is out of range.
  void validate() const;
  std::string describe() const;  // "loss 0.2, delay 50±20 ms, ..." or "none"
};

// Setup: wraps a transport; `imp` is validated (throws std::invalid_argument). Each direction
// draws from its own stream of the seed, so the same seed gives the same fate to the same traffic.
std::unique_ptr<ServerTransport> impair(std::unique_ptr<ServerTransport> inner, const Impairment& imp);
std::unique_ptr<ClientTransport> impair(std::unique_ptr<ClientTransport> inner, const Impairment& imp);
std::unique_ptr<ClientGroup> impair(std::unique_ptr<ClientGroup> inner, const Impairment& imp);

// What the impairment in front of a transport did (its stats().impaired): all zero without one.
template <class Transport>
ImpairCounters impairCounters(const Transport& t) {
  return t.stats().impaired;
}

// Setup: the transport the configuration names, with the impairment in front when it has any
// (logged as a warning: an impaired link is a drill, never an accident). Throws as
// wire::make*Transport and impair() do.
std::unique_ptr<ServerTransport> makeServerTransport(const wire::TransportConfig& c, const Impairment& imp);
std::unique_ptr<ClientTransport> makeClientTransport(const wire::TransportConfig& c, const Impairment& imp);
std::unique_ptr<ClientGroup> makeClientGroup(const wire::TransportConfig& c, std::size_t members,
                                             const Impairment& imp);

// The command-line options every tool shares: --loss --delay-ms --jitter-ms --reorder
// --duplicate --corrupt --outage T:D (repeatable) --impair-seed. Call finishImpairment after
// parsing: it turns the --outage strings into outages and validates.
struct ImpairmentOptions {
  Impairment imp;
  std::vector<std::string> outages;
};
void addImpairmentOptions(CLI::App& app, ImpairmentOptions& o);
Impairment finishImpairment(const ImpairmentOptions& o);  // throws std::invalid_argument

}  // namespace ariadne::netsim
