// The user-space link impairment shim (proto/impair.h) around REAL UDP sockets on loopback:
// its options are validated and parsed, and a wrapped transport loses, delays, jitters,
// reorders, duplicates and corrupts datagrams from a seed, each way, cuts the link in an outage,
// and keeps the members of a client group apart. No mock of a transport anywhere: the test owns
// a real UDP server socket and real client sockets, and pumps the wrapped side, since the shim
// releases what is due only when its send, wait or receive is called. Every loop is bounded in
// count and in time; delay bounds are strict below and generous above (a noisy 2-core VM).
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "ariadne/netsim/impair.h"
#include "ariadne/wire/transport.h"
#include "ariadne/wire/udp_transport.h"

using namespace ariadne::wire;
using namespace ariadne::netsim;

namespace {

std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
double msSince(std::int64_t t0) { return double(nowNs() - t0) * 1e-6; }

// A datagram of `size` bytes (>= 4) carrying `seq` in its first four bytes and a pattern after.
std::vector<std::uint8_t> payload(std::uint32_t seq, std::size_t size = 32) {
  std::vector<std::uint8_t> d(std::max<std::size_t>(size, 4));
  std::memcpy(d.data(), &seq, 4);
  for (std::size_t i = 4; i < d.size(); ++i) d[i] = std::uint8_t(seq * 31u + i * 7u);
  return d;
}
std::uint32_t seqOf(std::span<const std::uint8_t> d) {
  std::uint32_t s = 0xFFFFFFFFu;
  if (d.size() >= 4) std::memcpy(&s, d.data(), 4);
  return s;
}

struct Arrival {
  std::vector<std::uint8_t> bytes;
  PeerId peer = 0;
  std::int64_t t_ns = 0;
};

// A real UDP server on 127.0.0.1 (any free port), optionally wrapped; the wrapper reports the
// inner transport's port.
struct Server {
  std::unique_ptr<ServerTransport> t;
  std::uint16_t port = 0;
  std::vector<Arrival> got;

  explicit Server(const Impairment* imp = nullptr) {
    auto raw = makeUdpServer("127.0.0.1", 0);
    t = imp ? impair(std::move(raw), *imp) : std::move(raw);
    port = t->port();
  }
  // One receive call; what arrives is recorded (and handed to `also`, e.g. an echo).
  void pump(int timeout_ms, const std::function<void(const Arrival&)>& also = {}) {
    t->receive(timeout_ms, [&](std::span<const std::uint8_t> d, PeerId p) {
      got.push_back({{d.begin(), d.end()}, p, nowNs()});
      if (also) also(got.back());
    });
  }
  // Pumps until `want` datagrams in all have arrived or `max_ms` have passed; false then.
  bool drainUntil(std::size_t want, double max_ms) {
    const std::int64_t t0 = nowNs();
    while (got.size() < want && msSince(t0) < max_ms) pump(2);
    return got.size() >= want;
  }
  // Pumps until the wrapped server's counters say `done` or `max_ms` have passed; false then.
  bool pumpUntilCounters(const std::function<bool(const ImpairCounters&)>& done, double max_ms) {
    const std::int64_t t0 = nowNs();
    while (!done(impairCounters(*t))) {
      if (msSince(t0) >= max_ms) return false;
      pump(2);
    }
    return true;
  }
};

// Everything a (wrapped or not) client transport has waiting right now, after up to timeout_ms.
void drainClient(ClientTransport& c, double timeout_ms, std::vector<Arrival>& into) {
  std::array<std::uint8_t, 2048> buf{};
  if (!c.wait(timeout_ms)) return;
  while (const std::size_t n = c.receive(buf)) into.push_back({{buf.begin(), buf.begin() + n}, 0, nowNs()});
}

// Sends seq 0..n-1 from a client wrapped with `imp` to a plain server in bursts, draining the
// server after each burst until everything the shim passed has arrived (so the kernel never
// drops anything and every missing datagram was lost by the shim). Returns the received seqs.
struct LossRun {
  std::multiset<std::uint32_t> received;
  ImpairCounters counters;
};
LossRun sendThroughImpairedClient(const Impairment& imp, std::uint32_t n, std::uint32_t burst = 50) {
  Server server;
  auto client = impair(makeUdpClient("127.0.0.1", server.port), imp);
  for (std::uint32_t k = 0; k < n;) {
    for (std::uint32_t b = 0; b < burst && k < n; ++b, ++k) client->send(Stream::Pose, payload(k));
    if (!server.drainUntil(impairCounters(*client).passed, 1000)) {
      ADD_FAILURE() << "after " << k << " sent, " << server.got.size() << " arrived but the shim passed "
                    << impairCounters(*client).passed;
      break;
    }
  }
  LossRun r;
  for (const auto& a : server.got) r.received.insert(seqOf(a.bytes));
  r.counters = impairCounters(*client);
  EXPECT_EQ(server.got.size(), r.counters.passed) << "the kernel dropped or the shim miscounted";
  return r;
}

std::set<std::uint32_t> lostSeqs(std::uint64_t seed, std::uint32_t n) {
  Impairment imp;
  imp.loss = 0.25;
  imp.seed = seed;
  const LossRun r = sendThroughImpairedClient(imp, n);
  std::set<std::uint32_t> lost;
  for (std::uint32_t k = 0; k < n; ++k)
    if (!r.received.count(k)) lost.insert(k);
  return lost;
}

template <class F>
void expectInvalidNaming(F f, const std::string& option, const std::string& what) {
  SCOPED_TRACE(what);
  try {
    f();
    ADD_FAILURE() << what << ": no std::invalid_argument thrown";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(option), std::string::npos) << "message '" << e.what() << "' lacks " << option;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options: validation, description, parsing.

TEST(ImpairOptions, DefaultIsNoImpairmentAndDescribesAsNone) {
  const Impairment imp;
  EXPECT_FALSE(imp.any());
  EXPECT_EQ(imp.describe(), "none");
  EXPECT_NO_THROW(imp.validate());
  Impairment lossy;
  lossy.loss = 0.1;
  EXPECT_TRUE(lossy.any());
  EXPECT_NE(lossy.describe(), "none");
  Impairment cut;
  cut.outages.push_back({1, 2});
  EXPECT_TRUE(cut.any()) << "an outage alone is an impairment";
}

TEST(ImpairOptions, DescribeNamesEveryImpairmentAndTheSeed) {
  Impairment imp;
  imp.loss = 0.2;
  imp.delay_ms = 50;
  imp.jitter_ms = 20;
  imp.reorder = 0.1;
  imp.duplicate = 0.05;
  imp.corrupt = 0.01;
  imp.outages.push_back({3, 2});
  imp.seed = 42;
  const std::string d = imp.describe();
  SCOPED_TRACE(d);
  for (const char* part :
       {"loss 0.2", "delay 50±20 ms", "reorder 0.1", "duplicate 0.05", "corrupt 0.01", "outage 2 s at 3 s", "seed 42"})
    EXPECT_NE(d.find(part), std::string::npos) << "missing '" << part << "'";
}

TEST(ImpairOptions, ValidateRejectsOutOfRangeValuesNamingTheOption) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto with = [](auto set) {
    Impairment imp;
    set(imp);
    return imp;
  };
  expectInvalidNaming([&] { with([](Impairment& i) { i.loss = 1.5; }).validate(); }, "--loss", "loss 1.5");
  expectInvalidNaming([&] { with([](Impairment& i) { i.loss = -0.1; }).validate(); }, "--loss", "loss -0.1");
  expectInvalidNaming([&] { with([](Impairment& i) { i.delay_ms = -1; }).validate(); }, "--delay-ms", "delay -1");
  expectInvalidNaming([&] { with([nan](Impairment& i) { i.jitter_ms = nan; }).validate(); }, "--jitter-ms",
                      "jitter NaN");
  expectInvalidNaming([&] { with([](Impairment& i) { i.reorder = 2; }).validate(); }, "--reorder", "reorder 2");
  expectInvalidNaming([&] { with([nan](Impairment& i) { i.duplicate = nan; }).validate(); }, "--duplicate",
                      "duplicate NaN");
  expectInvalidNaming([&] { with([](Impairment& i) { i.corrupt = 1.01; }).validate(); }, "--corrupt", "corrupt 1.01");
  expectInvalidNaming([&] { with([](Impairment& i) {
                              i.outages.push_back({1, 0});
                            }).validate(); }, "--outage",
                      "outage duration 0");
  expectInvalidNaming([&] { with([](Impairment& i) {
                              i.outages.push_back({-1, 1});
                            }).validate(); }, "--outage",
                      "outage start -1");
  // Edges are in range.
  EXPECT_NO_THROW(with([](Impairment& i) {
                    i.loss = 1;
                    i.corrupt = 0;
                    i.delay_ms = 0;
                  }).validate());
}

TEST(ImpairOptions, WrappingValidatesAndThrowsNamingTheOption) {
  Impairment imp;
  imp.loss = 1.5;
  Server server;
  expectInvalidNaming([&] { impair(makeUdpClient("127.0.0.1", server.port), imp); }, "--loss", "client wrap");
  expectInvalidNaming([&] { impair(makeUdpServer("127.0.0.1", 0), imp); }, "--loss", "server wrap");
  expectInvalidNaming([&] { impair(makeUdpClientGroup("127.0.0.1", server.port, 2), imp); }, "--loss", "group wrap");
}

TEST(ImpairOptions, FinishParsesOutageStringsAsStartColonDuration) {
  ImpairmentOptions o;
  o.outages = {"3:2", "0.5:0.25"};
  const Impairment imp = finishImpairment(o);
  ASSERT_EQ(imp.outages.size(), 2u);
  EXPECT_DOUBLE_EQ(imp.outages[0].start_s, 3);
  EXPECT_DOUBLE_EQ(imp.outages[0].duration_s, 2);
  EXPECT_DOUBLE_EQ(imp.outages[1].start_s, 0.5);
  EXPECT_DOUBLE_EQ(imp.outages[1].duration_s, 0.25);
}

TEST(ImpairOptions, FinishRejectsMalformedOutageNamingTheOption) {
  for (const char* bad : {"3", "a:b", "3:2x", ":2", "3:", "3:0", "-1:2", "3:2:1"}) {
    ImpairmentOptions o;
    o.outages = {bad};
    expectInvalidNaming([&] { finishImpairment(o); }, "--outage", std::string("--outage '") + bad + "'");
  }
}

TEST(ImpairOptions, CommandLineSetsEveryFieldAndRepeatsOutages) {
  CLI::App app("test");
  ImpairmentOptions o;
  addImpairmentOptions(app, o);
  const char* argv[] = {"prog",      "--loss",   "0.1",         "--delay-ms",    "40",        "--jitter-ms", "5",
                        "--reorder", "0.2",      "--duplicate", "0.05",          "--corrupt", "0.01",        "--outage",
                        "3:2",       "--outage", "10:0.5",      "--impair-seed", "99"};
  ASSERT_NO_THROW(app.parse(int(std::size(argv)), argv));
  const Impairment imp = finishImpairment(o);
  EXPECT_DOUBLE_EQ(imp.loss, 0.1);
  EXPECT_DOUBLE_EQ(imp.delay_ms, 40);
  EXPECT_DOUBLE_EQ(imp.jitter_ms, 5);
  EXPECT_DOUBLE_EQ(imp.reorder, 0.2);
  EXPECT_DOUBLE_EQ(imp.duplicate, 0.05);
  EXPECT_DOUBLE_EQ(imp.corrupt, 0.01);
  EXPECT_EQ(imp.seed, 99u);
  ASSERT_EQ(imp.outages.size(), 2u);
  EXPECT_DOUBLE_EQ(imp.outages[0].start_s, 3);
  EXPECT_DOUBLE_EQ(imp.outages[0].duration_s, 2);
  EXPECT_DOUBLE_EQ(imp.outages[1].start_s, 10);
  EXPECT_DOUBLE_EQ(imp.outages[1].duration_s, 0.5);
}

TEST(ImpairOptions, CommandLineOutOfRangeIsRejectedByFinishNamingTheOption) {
  CLI::App app("test");
  ImpairmentOptions o;
  addImpairmentOptions(app, o);
  const char* argv[] = {"prog", "--jitter-ms", "-3"};
  ASSERT_NO_THROW(app.parse(int(std::size(argv)), argv));
  expectInvalidNaming([&] { finishImpairment(o); }, "--jitter-ms", "--jitter-ms -3");
}

// ---------------------------------------------------------------------------------------------
// Loss and the seed.

TEST(ImpairCountersOf, PlainTransportsHaveZeroCountersAndNoImpairmentPassesEverything) {
  Server plain;
  const auto zero = impairCounters(*plain.t);
  EXPECT_EQ(zero.passed + zero.lost + zero.outage_lost + zero.duplicated + zero.reordered + zero.corrupted, 0u);
  const LossRun r = sendThroughImpairedClient(Impairment{}, 500);
  EXPECT_EQ(r.received.size(), 500u);
  for (std::uint32_t k = 0; k < 500; ++k) EXPECT_EQ(r.received.count(k), 1u) << "seq " << k;
  EXPECT_EQ(r.counters.passed, 500u);
  EXPECT_EQ(r.counters.lost + r.counters.outage_lost + r.counters.duplicated + r.counters.reordered +
                r.counters.corrupted,
            0u);
}

TEST(ImpairLoss, QuarterLossOnClientSendsDeliversThreeQuartersAndCountersAddUp) {
  constexpr std::uint32_t n = 4000;
  Impairment imp;
  imp.loss = 0.25;
  imp.seed = 12345;
  SCOPED_TRACE("seed 12345, loss 0.25, n 4000");
  const LossRun r = sendThroughImpairedClient(imp, n);
  const double sigma = std::sqrt(n * 0.75 * 0.25);
  EXPECT_NEAR(double(r.received.size()), 0.75 * n, 4 * sigma) << "received " << r.received.size();
  EXPECT_EQ(r.counters.passed + r.counters.lost, n);
  EXPECT_EQ(r.counters.passed, r.received.size());
  EXPECT_EQ(r.counters.outage_lost + r.counters.duplicated + r.counters.reordered + r.counters.corrupted, 0u);
  for (std::uint32_t k : r.received) EXPECT_LT(k, n);
  EXPECT_EQ(std::set<std::uint32_t>(r.received.begin(), r.received.end()).size(), r.received.size())
      << "a datagram arrived twice without duplication";
}

TEST(ImpairLoss, QuarterLossOnServerReceivesDeliversThreeQuarters) {
  constexpr std::uint32_t n = 2000;
  Impairment imp;
  imp.loss = 0.25;
  imp.seed = 777;
  SCOPED_TRACE("seed 777, loss 0.25, n 2000, server-side wrap");
  Server server(&imp);
  auto client = makeUdpClient("127.0.0.1", server.port);
  for (std::uint32_t k = 0; k < n;) {
    for (int b = 0; b < 50 && k < n; ++b, ++k) client->send(Stream::Pose, payload(k));
    // Everything sent so far reached the shim once passed + lost covers it.
    if (!server.pumpUntilCounters([k](const ImpairCounters& c) { return c.passed + c.lost >= k; }, 1000)) {
      const auto c = impairCounters(*server.t);
      ADD_FAILURE() << "after " << k << " sent: passed " << c.passed << " + lost " << c.lost;
      break;
    }
  }
  const auto c = impairCounters(*server.t);
  const double sigma = std::sqrt(n * 0.75 * 0.25);
  EXPECT_EQ(c.passed + c.lost, n);
  EXPECT_EQ(c.passed, server.got.size());
  EXPECT_NEAR(double(server.got.size()), 0.75 * n, 4 * sigma) << "received " << server.got.size();
}

TEST(ImpairSeed, SameSeedLosesTheSameSequenceNumbersAndAnotherSeedOthers) {
  constexpr std::uint32_t n = 600;
  const auto a = lostSeqs(7, n);
  const auto b = lostSeqs(7, n);
  const auto c = lostSeqs(8, n);
  SCOPED_TRACE("seeds 7, 7, 8; loss 0.25; n 600");
  EXPECT_GT(a.size(), 0u);
  EXPECT_EQ(a, b) << "seed 7 lost " << a.size() << " then " << b.size();
  EXPECT_NE(a, c) << "seeds 7 and 8 lost the same " << a.size() << " datagrams";
}

TEST(ImpairSeed, EachDirectionDrawsFromItsOwnStream) {
  // Same seed, same traffic: outgoing on a client and incoming on a server have different fates.
  constexpr std::uint32_t n = 400;
  Impairment imp;
  imp.loss = 0.25;
  imp.seed = 7;
  const auto out = lostSeqs(7, n);
  Server server(&imp);
  auto client = makeUdpClient("127.0.0.1", server.port);
  for (std::uint32_t k = 0; k < n;) {
    for (int b = 0; b < 50 && k < n; ++b, ++k) client->send(Stream::Pose, payload(k));
    if (!server.pumpUntilCounters([k](const ImpairCounters& c) { return c.passed + c.lost >= k; }, 1000)) {
      const auto c = impairCounters(*server.t);
      ADD_FAILURE() << "after " << k << " sent: passed " << c.passed << " + lost " << c.lost;
      break;
    }
  }
  std::set<std::uint32_t> in;
  for (std::uint32_t k = 0; k < n; ++k) in.insert(k);
  for (const auto& g : server.got) in.erase(seqOf(g.bytes));
  SCOPED_TRACE("seed 7, loss 0.25, n 400");
  EXPECT_EQ(impairCounters(*server.t).lost, in.size());
  EXPECT_NE(out, in) << "client-out and server-in drew the same " << in.size() << " losses";
}

// ---------------------------------------------------------------------------------------------
// Delay and jitter, each side.

TEST(ImpairDelay, ServerWrapDelaysIncomingAndOutgoingByAtLeastDelayMinusJitter) {
  // Server wrapped with 30±10 ms: a datagram reaches the server's callback no earlier than 20 ms
  // after the client sent it, the delays vary, and the echo (sent from inside the callback)
  // comes back intact no earlier than 40 ms after the send.
  Impairment imp;
  imp.delay_ms = 30;
  imp.jitter_ms = 10;
  imp.seed = 3;
  SCOPED_TRACE("seed 3, delay 30 ms, jitter 10 ms, server-side wrap");
  Server server(&imp);
  auto client = makeUdpClient("127.0.0.1", server.port);
  constexpr std::uint32_t n = 100;
  std::vector<std::int64_t> sent(n);
  std::vector<Arrival> echoes;
  const auto echo = [&](const Arrival& a) { server.t->send(a.peer, Stream::Pose, a.bytes); };
  for (std::uint32_t k = 0; k < n; ++k) {
    sent[k] = nowNs();
    client->send(Stream::Pose, payload(k));
    const std::int64_t t0 = nowNs();
    while (msSince(t0) < 2) {
      server.pump(1, echo);
      drainClient(*client, 0, echoes);
    }
  }
  const std::int64_t t0 = nowNs();
  while ((server.got.size() < n || echoes.size() < n) && msSince(t0) < 2000) {
    server.pump(1, echo);
    drainClient(*client, 1, echoes);
  }
  ASSERT_EQ(server.got.size(), n);
  ASSERT_EQ(echoes.size(), n);
  double lo = 1e9, hi = -1e9;
  for (const auto& a : server.got) {
    const std::uint32_t k = seqOf(a.bytes);
    ASSERT_LT(k, n);
    const double ms = double(a.t_ns - sent[k]) * 1e-6;
    EXPECT_GE(ms, 20.0 - 1.0) << "seq " << k << " arrived early";
    EXPECT_LT(ms, 40.0 + 200.0) << "seq " << k;
    lo = std::min(lo, ms);
    hi = std::max(hi, ms);
  }
  EXPECT_GT(hi - lo, 5.0) << "no jitter: one-way delays span [" << lo << ", " << hi << "] ms";
  for (const auto& e : echoes) {
    const std::uint32_t k = seqOf(e.bytes);
    ASSERT_LT(k, n);
    EXPECT_EQ(e.bytes, payload(k)) << "echo of seq " << k << " changed";
    const double ms = double(e.t_ns - sent[k]) * 1e-6;
    EXPECT_GE(ms, 40.0 - 1.0) << "echo of seq " << k << " was not delayed both ways";
    EXPECT_LT(ms, 80.0 + 200.0) << "echo of seq " << k;
  }
}

TEST(ImpairDelay, ClientWrapDelaysOutgoingAndWaitFlushesThem) {
  // Client wrapped with 30±10 ms: its datagrams leave only when its wait() runs, no earlier than
  // 20 ms after send() was called, with varying delay.
  Impairment imp;
  imp.delay_ms = 30;
  imp.jitter_ms = 10;
  imp.seed = 4;
  SCOPED_TRACE("seed 4, delay 30 ms, jitter 10 ms, client-side wrap");
  Server server;
  auto client = impair(makeUdpClient("127.0.0.1", server.port), imp);
  constexpr std::uint32_t n = 100;
  std::vector<std::int64_t> sent(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    sent[k] = nowNs();
    client->send(Stream::Pose, payload(k));
    const std::int64_t t0 = nowNs();
    while (msSince(t0) < 2) {
      client->wait(0.5);
      server.pump(0);
    }
  }
  // Nothing more is sent: only wait() can release what is still held.
  const std::int64_t t0 = nowNs();
  while (server.got.size() < n && msSince(t0) < 2000) {
    client->wait(0.5);
    server.pump(0);
  }
  ASSERT_EQ(server.got.size(), n);
  EXPECT_EQ(impairCounters(*client).passed, n);
  double lo = 1e9, hi = -1e9;
  for (const auto& a : server.got) {
    const std::uint32_t k = seqOf(a.bytes);
    ASSERT_LT(k, n);
    EXPECT_EQ(a.bytes, payload(k));
    const double ms = double(a.t_ns - sent[k]) * 1e-6;
    EXPECT_GE(ms, 20.0 - 1.0) << "seq " << k << " left early";
    EXPECT_LT(ms, 40.0 + 200.0) << "seq " << k;
    lo = std::min(lo, ms);
    hi = std::max(hi, ms);
  }
  EXPECT_GT(hi - lo, 5.0) << "no jitter: delays span [" << lo << ", " << hi << "] ms";
}

TEST(ImpairDelay, ClientWrapFixedDelayMakesEchoRoundTripAtLeastTwiceTheDelay) {
  // 30 ms and no jitter, on the client: out 30 ms, back 30 ms; the plain server echoes at once.
  Impairment imp;
  imp.delay_ms = 30;
  Server server;
  auto client = impair(makeUdpClient("127.0.0.1", server.port), imp);
  constexpr std::uint32_t n = 20;
  std::vector<std::int64_t> sent(n);
  std::vector<Arrival> echoes;
  const auto echo = [&](const Arrival& a) { server.t->send(a.peer, Stream::Pose, a.bytes); };
  for (std::uint32_t k = 0; k < n; ++k) {
    sent[k] = nowNs();
    client->send(Stream::Pose, payload(k));
    const std::int64_t t0 = nowNs();
    while (msSince(t0) < 5) {
      drainClient(*client, 0.5, echoes);
      server.pump(0, echo);
    }
  }
  const std::int64_t t0 = nowNs();
  while (echoes.size() < n && msSince(t0) < 2000) {
    drainClient(*client, 1, echoes);
    server.pump(0, echo);
  }
  ASSERT_EQ(server.got.size(), n);
  ASSERT_EQ(echoes.size(), n);
  for (const auto& a : server.got) {
    const std::uint32_t k = seqOf(a.bytes);
    ASSERT_LT(k, n);
    const double ms = double(a.t_ns - sent[k]) * 1e-6;
    EXPECT_GE(ms, 30.0) << "seq " << k << " reached the server early";
    EXPECT_LT(ms, 30.0 + 200.0) << "seq " << k;
  }
  for (std::size_t i = 0; i < echoes.size(); ++i) {
    const std::uint32_t k = seqOf(echoes[i].bytes);
    ASSERT_LT(k, n);
    EXPECT_EQ(k, i) << "a fixed delay does not reorder";
    const double ms = double(echoes[i].t_ns - sent[k]) * 1e-6;
    EXPECT_GE(ms, 60.0) << "echo of seq " << k << " came back early";
    EXPECT_LT(ms, 60.0 + 200.0) << "echo of seq " << k;
  }
}

// ---------------------------------------------------------------------------------------------
// Reordering, duplication, corruption.

TEST(ImpairReorder, HalfReorderSwapsNeighboursAndLosesNothing) {
  constexpr std::uint32_t n = 500;
  Impairment imp;
  imp.reorder = 0.5;
  imp.seed = 21;
  SCOPED_TRACE("seed 21, reorder 0.5, n 500, client-side wrap");
  Server server;
  auto client = impair(makeUdpClient("127.0.0.1", server.port), imp);
  for (std::uint32_t k = 0; k < n;) {
    for (int b = 0; b < 25 && k < n; ++b, ++k) client->send(Stream::Pose, payload(k));
    if (!server.drainUntil(impairCounters(*client).passed, 1000)) break;  // asserted below
  }
  // The last held datagram goes out on its own after a while, when wait() runs.
  const std::int64_t t0 = nowNs();
  while (server.got.size() < n && msSince(t0) < 2000) {
    client->wait(1);
    server.pump(1);
  }
  ASSERT_EQ(server.got.size(), n);
  std::vector<std::uint32_t> order;
  for (const auto& a : server.got) order.push_back(seqOf(a.bytes));
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::uint32_t k = 0; k < n; ++k) ASSERT_EQ(sorted[k], k) << "seq " << k << " lost or doubled";
  int inversions = 0;
  for (std::size_t i = 1; i < n; ++i) inversions += order[i] < order[i - 1];
  EXPECT_GT(inversions, 0) << "nothing arrived out of order";
  for (std::size_t i = 0; i < n; ++i)
    EXPECT_LE(std::abs(int(order[i]) - int(i)), 1)
        << "seq " << order[i] << " arrived at " << i << ": held back further than the next datagram";
  const auto c = impairCounters(*client);
  EXPECT_GT(c.reordered, 0u);
  EXPECT_EQ(c.passed, n);
  EXPECT_EQ(c.lost, 0u);
}

TEST(ImpairDuplicate, DuplicatesArriveIdenticalAndMatchTheCounter) {
  constexpr std::uint32_t n = 500;
  Impairment imp;
  imp.duplicate = 0.3;
  imp.seed = 5;
  SCOPED_TRACE("seed 5, duplicate 0.3, n 500, client-side wrap");
  const LossRun r = sendThroughImpairedClient(imp, n);
  EXPECT_GT(r.received.size(), n);
  std::uint64_t twice = 0;
  for (std::uint32_t k = 0; k < n; ++k) {
    const auto c = r.received.count(k);
    EXPECT_TRUE(c == 1 || c == 2) << "seq " << k << " arrived " << c << " times";
    twice += c == 2;
  }
  EXPECT_EQ(twice, r.counters.duplicated);
  EXPECT_EQ(r.counters.passed, n + r.counters.duplicated);
  const double sigma = std::sqrt(n * 0.3 * 0.7);
  EXPECT_NEAR(double(twice), 0.3 * n, 4 * sigma);
}

TEST(ImpairDuplicate, EachDuplicateIsByteIdenticalToTheOriginal) {
  constexpr std::uint32_t n = 300;
  Impairment imp;
  imp.duplicate = 0.3;
  imp.seed = 6;
  SCOPED_TRACE("seed 6, duplicate 0.3, server-side wrap");
  Server server(&imp);
  auto client = makeUdpClient("127.0.0.1", server.port);
  for (std::uint32_t k = 0; k < n;) {
    for (int b = 0; b < 25 && k < n; ++b, ++k) client->send(Stream::Pose, payload(k, 16 + k % 48));
    if (!server.pumpUntilCounters([k](const ImpairCounters& c) { return c.passed >= k + c.duplicated; }, 1000)) {
      ADD_FAILURE() << "after " << k << " sent, only " << server.got.size() << " arrived";
      break;
    }
  }
  const auto c = impairCounters(*server.t);
  EXPECT_GT(c.duplicated, 0u);
  EXPECT_EQ(server.got.size(), n + c.duplicated);
  std::map<std::uint32_t, int> seen;
  for (const auto& a : server.got) {
    const std::uint32_t k = seqOf(a.bytes);
    ASSERT_LT(k, n);
    EXPECT_EQ(a.bytes, payload(k, 16 + k % 48)) << "copy of seq " << k << " differs";
    ++seen[k];
  }
  EXPECT_EQ(seen.size(), n);
}

TEST(ImpairCorrupt, FullCorruptionFlipsExactlyOneBitOfEveryDatagram) {
  constexpr int n = 300;
  const std::uint64_t seed = 0xC0FFEE;
  SCOPED_TRACE("payload seed 0xC0FFEE, impairment seed 9, corrupt 1.0, server-side wrap");
  Impairment imp;
  imp.corrupt = 1.0;
  imp.seed = 9;
  Server server(&imp);
  auto client = makeUdpClient("127.0.0.1", server.port);
  std::mt19937_64 rng(seed);
  std::vector<std::vector<std::uint8_t>> sent;
  for (int k = 0; k < n;) {
    for (int b = 0; b < 25 && k < n; ++b, ++k) {
      std::vector<std::uint8_t> d(1 + rng() % 200);
      for (auto& x : d) x = std::uint8_t(rng());
      client->send(Stream::Pose, d);
      sent.push_back(std::move(d));
    }
    if (!server.drainUntil(std::size_t(k), 1000)) break;  // asserted below
  }
  ASSERT_EQ(server.got.size(), std::size_t(n));
  std::set<std::size_t> flippedBits;  // bit index within the datagram
  for (int k = 0; k < n; ++k) {
    const auto& got = server.got[std::size_t(k)].bytes;
    const auto& want = sent[std::size_t(k)];
    ASSERT_EQ(got.size(), want.size()) << "datagram " << k;
    int bits = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      const int here = std::popcount(unsigned(got[i] ^ want[i]));
      if (here) flippedBits.insert(8 * i + std::size_t(std::countr_zero(unsigned(got[i] ^ want[i]))));
      bits += here;
    }
    EXPECT_EQ(bits, 1) << "datagram " << k << " of " << want.size() << " bytes";
  }
  EXPECT_GT(flippedBits.size(), 20u) << "the flipped bit is not spread over the datagram";
  EXPECT_EQ(impairCounters(*server.t).corrupted, std::uint64_t(n));
}

// ---------------------------------------------------------------------------------------------
// Outage.

TEST(ImpairOutage, OutageLosesEverythingBothWaysOnlyInsideTheWindow) {
  // Client wrapped with an outage 0.2 s in, 0.3 s long. Every 10 ms for 0.8 s the client sends a
  // datagram up and the server one down; the window is judged with 40 ms of margin each side.
  Impairment imp;
  imp.outages.push_back({0.2, 0.3});
  Server server;
  auto raw = makeUdpClient("127.0.0.1", server.port);
  const std::int64_t t0 = nowNs();  // at or just before the wrap
  auto client = impair(std::move(raw), imp);
  client->send(Stream::Control, payload(9999));
  server.drainUntil(1, 1000);
  ASSERT_EQ(server.got.size(), 1u) << "hello did not arrive";
  const PeerId peer = server.got[0].peer;
  server.got.clear();

  std::vector<double> upSent, downSent;  // seconds since t0, by seq
  std::vector<Arrival> down;
  for (std::uint32_t k = 0; k < 80; ++k) {
    const std::int64_t tick = t0 + std::int64_t(k + 3) * 10'000'000;  // from 30 ms on
    while (nowNs() < tick) {
      server.pump(0);
      drainClient(*client, 0.5, down);
    }
    upSent.push_back(double(nowNs() - t0) * 1e-9);
    client->send(Stream::Pose, payload(k));
    downSent.push_back(double(nowNs() - t0) * 1e-9);
    server.t->send(peer, Stream::Pose, payload(k));
    server.t->flush();                // a send outside receive() may be batched until flush()
    drainClient(*client, 0.5, down);  // pull the down datagram promptly
    server.pump(0);
  }
  const std::int64_t tEnd = nowNs();
  while (msSince(tEnd) < 100) {
    server.pump(1);
    drainClient(*client, 1, down);
  }
  std::set<std::uint32_t> upGot, downGot;
  for (const auto& a : server.got) upGot.insert(seqOf(a.bytes));
  for (const auto& a : down) downGot.insert(seqOf(a.bytes));
  constexpr double margin = 0.04;
  int inside = 0, outside = 0;
  for (std::uint32_t k = 0; k < 80; ++k) {
    for (const auto& [name, when, got] :
         {std::tuple{"up", upSent[k], &upGot}, std::tuple{"down", downSent[k], &downGot}}) {
      const bool arrived = got->count(k) > 0;
      if (when < 0.2 - margin || when > 0.5 + margin) {
        ++outside;
        EXPECT_TRUE(arrived) << name << " seq " << k << " sent at " << when << " s was lost outside the outage";
      } else if (when > 0.2 + margin && when < 0.5 - margin) {
        ++inside;
        EXPECT_FALSE(arrived) << name << " seq " << k << " sent at " << when << " s passed during the outage";
      }
    }
  }
  EXPECT_GT(inside, 20);
  EXPECT_GT(outside, 40);
  const auto c = impairCounters(*client);
  const std::uint64_t missing = (80 - upGot.size()) + (80 - downGot.size());
  EXPECT_GT(c.outage_lost, 0u);
  EXPECT_EQ(c.outage_lost, missing);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.passed + c.outage_lost, 1u + 160u) << "every datagram either way passed or was cut";
}

TEST(ImpairOutage, DatagramsStillDelayedWhenTheOutageStartsAreLost) {
  // Client wrapped with 100 ms of delay and an outage 0.2 s in, 0.2 s long. A datagram is lost
  // when it enters during the outage and also when it is still in flight then: sent in about
  // [0.1, 0.4) s it is lost; sent well before 0.1 s or after 0.4 s it passes (40 ms margins).
  Impairment imp;
  imp.delay_ms = 100;
  imp.outages.push_back({0.2, 0.2});
  Server server;
  auto raw = makeUdpClient("127.0.0.1", server.port);
  const std::int64_t t0 = nowNs();  // at or just before the wrap
  auto client = impair(std::move(raw), imp);
  std::vector<double> sentAt;
  for (std::uint32_t k = 0; k < 55; ++k) {  // every 10 ms from 0 to 0.54 s
    const std::int64_t tick = t0 + std::int64_t(k) * 10'000'000;
    while (nowNs() < tick) {
      client->wait(0.5);
      server.pump(0);
    }
    sentAt.push_back(double(nowNs() - t0) * 1e-9);
    client->send(Stream::Pose, payload(k));
  }
  const std::int64_t tEnd = nowNs();
  while (msSince(tEnd) < 300) {  // the last ones are due 100 ms on
    client->wait(1);
    server.pump(0);
  }
  std::set<std::uint32_t> got;
  for (const auto& a : server.got) got.insert(seqOf(a.bytes));
  constexpr double margin = 0.04;
  int inFlight = 0;
  for (std::uint32_t k = 0; k < sentAt.size(); ++k) {
    const double t = sentAt[k];
    if (t < 0.1 - margin || t > 0.4 + margin)
      EXPECT_TRUE(got.count(k)) << "seq " << k << " sent at " << t << " s (due " << t + 0.1 << " s) was lost";
    else if (t > 0.1 + margin && t < 0.4 - margin) {
      EXPECT_FALSE(got.count(k)) << "seq " << k << " sent at " << t << " s (due " << t + 0.1 << " s) passed";
      inFlight += t < 0.2;
    }
  }
  EXPECT_GT(inFlight, 3) << "too few datagrams were in flight when the outage began";
  const auto c = impairCounters(*client);
  EXPECT_EQ(c.outage_lost, sentAt.size() - got.size());
  EXPECT_EQ(c.passed, got.size());
}

// ---------------------------------------------------------------------------------------------
// Client group.

TEST(ImpairGroup, MembersStayDistinctPeersAndEchoesReturnToTheirMemberAfterBothDelays) {
  Impairment imp;
  imp.delay_ms = 5;
  Server server;
  auto group = impair(makeUdpClientGroup("127.0.0.1", server.port, 4), imp);
  ASSERT_EQ(group->size(), 4u);
  constexpr int rounds = 5;
  std::map<std::uint32_t, std::int64_t> sent;  // member * 100 + round -> send time
  std::map<std::size_t, std::vector<std::uint32_t>> back;
  std::map<std::uint32_t, std::set<PeerId>> peersOfMember;
  std::vector<double> rtts;
  // As a server does for a source with a session: its passing id made lasting.
  const auto echo = [&](const Arrival& a) {
    const PeerId lasting = server.t->adopt(a.peer);
    peersOfMember[seqOf(a.bytes) / 100].insert(lasting);
    server.t->send(lasting, Stream::Pose, a.bytes);
  };
  const auto onGroup = [&](std::size_t m, std::span<const std::uint8_t> d) {
    const std::uint32_t s = seqOf(d);
    back[m].push_back(s);
    if (sent.count(s)) rtts.push_back(msSince(sent[s]));
  };
  for (int r = 0; r < rounds; ++r)
    for (std::uint32_t m = 0; m < 4; ++m) {
      const std::uint32_t s = m * 100 + std::uint32_t(r);
      sent[s] = nowNs();
      group->send(m, Stream::Pose, payload(s));
      group->receive(0.5, onGroup);
      server.pump(0, echo);
    }
  const std::int64_t t0 = nowNs();
  std::size_t total = 0;
  while (total < 4u * rounds && msSince(t0) < 2000) {
    group->receive(1, onGroup);
    server.pump(0, echo);
    total = 0;
    for (const auto& [m, v] : back) total += v.size();
  }
  ASSERT_EQ(server.got.size(), 4u * rounds);
  std::set<PeerId> peers;
  for (const auto& [m, ids] : peersOfMember) peers.insert(ids.begin(), ids.end());
  EXPECT_EQ(peers.size(), 4u) << "the server did not see four distinct peers";
  for (std::uint32_t m = 0; m < 4; ++m) {
    EXPECT_EQ(peersOfMember[m].size(), 1u) << "member " << m << " appeared as several peers";
    ASSERT_EQ(back[m].size(), std::size_t(rounds)) << "member " << m;
    for (std::uint32_t s : back[m]) EXPECT_EQ(s / 100, m) << "echo of " << s << " reached member " << m;
  }
  ASSERT_EQ(rtts.size(), 4u * rounds);
  for (double ms : rtts) {
    EXPECT_GE(ms, 10.0) << "an echo came back before 5 ms each way";
    EXPECT_LT(ms, 10.0 + 200.0);
  }
  EXPECT_EQ(impairCounters(*group).passed, 2u * 4u * rounds);
}

// ---------------------------------------------------------------------------------------------
// The transport contracts through the shim.

TEST(ImpairServer, AnswerSentFromInsideTheCallbackLeavesByTheTimeReceiveReturns) {
  // transport.h: "UDP batches sends within a receive()": what the callback sends goes out by the
  // end of that receive(). Wrapped with no delay, the answer must then reach the client while
  // the server does nothing more (no further receive, no flush).
  Impairment imp;
  imp.loss = 0;  // nothing: the wrapper alone
  Server server(&imp);
  auto client = makeUdpClient("127.0.0.1", server.port);
  client->send(Stream::Control, payload(1));
  const std::int64_t t0 = nowNs();
  while (server.got.empty() && msSince(t0) < 1000)
    server.pump(2, [&](const Arrival& a) { server.t->send(a.peer, Stream::Pose, payload(2)); });
  ASSERT_EQ(server.got.size(), 1u);
  std::vector<Arrival> back;
  drainClient(*client, 200, back);
  ASSERT_EQ(back.size(), 1u) << "the answer was still queued after receive() returned";
  EXPECT_EQ(back[0].bytes, payload(2));
}

TEST(ImpairClient, ReceiveWithoutWaitHandsOutADatagramAlreadyWaiting) {
  // ClientTransport::receive: "the next waiting datagram into buf; 0 when none is waiting". With
  // no impairment at all, a datagram that has sat in the socket for 50 ms is waiting.
  Server server;
  auto client = impair(makeUdpClient("127.0.0.1", server.port), Impairment{});
  client->send(Stream::Control, payload(1));
  server.drainUntil(1, 1000);
  ASSERT_EQ(server.got.size(), 1u);
  server.t->send(server.got[0].peer, Stream::Pose, payload(2));
  server.t->flush();  // a send outside receive() may be batched until flush()
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::array<std::uint8_t, 256> buf{};
  const std::size_t n = client->receive(buf);
  EXPECT_EQ(n, payload(2).size()) << "receive() returned " << n << " with a datagram waiting";
  if (n == 0) {  // it is not lost: the next wait() has it
    EXPECT_TRUE(client->wait(0));
    EXPECT_EQ(client->receive(buf), payload(2).size());
  }
}

TEST(UdpServerTransport, AnswersQueuedBeforeNewPeersArriveInTheSameBatchReachTheirPeers) {
  // An answer queued from inside the callback must not point into the peer table: new peers later
  // in the same recvmmsg batch grow it (ASan found the server's sendmmsg reading the freed table,
  // the answers then went to a garbage address or not at all).
  Server server;
  auto first = makeUdpClient("127.0.0.1", server.port);
  first->send(Stream::Control, payload(0));
  ASSERT_TRUE(server.drainUntil(1, 1000));  // the first peer is known: the table holds one
  constexpr std::uint32_t kNew = 16;
  std::vector<std::unique_ptr<ClientTransport>> clients;
  clients.push_back(std::move(first));
  for (std::uint32_t k = 0; k < kNew; ++k) clients.push_back(makeUdpClient("127.0.0.1", server.port));
  for (std::uint32_t k = 0; k <= kNew; ++k) clients[k]->send(Stream::Control, payload(100 + k));  // known peer first
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // all waiting: one receive takes one batch
  const auto echo = [&](const Arrival& a) { server.t->send(a.peer, Stream::Pose, payload(seqOf(a.bytes) + 1000)); };
  const std::int64_t t0 = nowNs();
  while (server.got.size() < 2 + kNew && msSince(t0) < 1000) server.pump(2, echo);
  ASSERT_EQ(server.got.size(), 2 + kNew);
  for (std::uint32_t k = 0; k <= kNew; ++k) {
    std::vector<Arrival> back;
    drainClient(*clients[k], 500, back);
    ASSERT_EQ(back.size(), 1u) << "client " << k << " got no answer";
    EXPECT_EQ(back[0].bytes, payload(1100 + k)) << "client " << k;
  }
}
