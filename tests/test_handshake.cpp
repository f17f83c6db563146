// The handshake's parts without a server process: the client's attempt and its backoff, the
// server's cookies and remembered nonces, and the UDP transport's passing and lasting peers.
#include <gtest/gtest.h>

#include "ariadne/wire/handshake.h"
#include "ariadne/wire/udp_transport.h"

using namespace ariadne::wire;

namespace {
constexpr std::int64_t kS = 1'000'000'000;
const Key kPsk{7, 7, 7};

Envelope opened(const std::vector<std::uint8_t>& d) {
  SecureLink l;
  l.setKey(kPsk);
  Envelope e;
  EXPECT_EQ(l.unpack(d, e, false), FrameStatus::Ok);
  return e;
}
}  // namespace

TEST(HelloAttempt, CopiesShareTheNonceAndBackOffToOneSecond) {
  HelloAttempt a(HelloParams{}, kPsk);
  a.begin(0);
  std::vector<std::int64_t> at;
  std::string nonce;
  for (std::int64_t t = 0; t < 10 * kS; t += kS / 1000)
    if (a.due(t)) {
      const Envelope e = opened(a.copy(t));
      if (nonce.empty()) nonce = e.hello().client_nonce();
      EXPECT_EQ(e.hello().client_nonce(), nonce);
      EXPECT_EQ(e.hello().echo_ns(), t);
      at.push_back(t);
    }
  ASSERT_GE(at.size(), 8u);
  EXPECT_EQ(at[1] - at[0], kS / 4);  // the first timeout, no round trip known yet
  for (std::size_t k = 2; k < at.size(); ++k) {
    EXPECT_GE(at[k] - at[k - 1], at[k - 1] - at[k - 2]) << "copy " << k;
    EXPECT_LE(at[k] - at[k - 1], kS + kS / 1000) << "copy " << k;
  }
  a.begin(at.back());
  EXPECT_NE(opened(a.copy(at.back())).hello().client_nonce(), nonce);  // a new attempt, a new nonce
}

TEST(HelloAttempt, AChallengeBringsTheCookieBackAtOnceAndTheEchoSetsTheTimeout) {
  HelloAttempt a(HelloParams{}, kPsk);
  a.begin(kS);
  const Envelope first = opened(a.copy(kS));
  EXPECT_TRUE(first.hello().cookie().empty());
  SecureLink hs;
  hs.setKey(kPsk);
  Envelope c;
  makeChallenge(first.hello(), "0123456789abcdef", c);
  const std::int64_t back = kS + 600'000'000;  // a 0.6 s round trip
  EXPECT_EQ(a.take(hs.pack(c), back).kind, Answer::Kind::Challenge);
  EXPECT_NEAR(a.rttS(), 0.6, 1e-9);
  EXPECT_TRUE(a.due(back));
  const Envelope second = opened(a.copy(back));
  EXPECT_EQ(second.hello().cookie(), "0123456789abcdef");
  EXPECT_EQ(second.hello().client_nonce(), first.hello().client_nonce());
  EXPECT_EQ(a.nextDue() - back, std::int64_t(0.9 * 1e9));  // 1.5 × the round trip
  // A Challenge to another nonce, or under another key, is not this attempt's.
  Envelope other = c;
  other.mutable_challenge()->set_client_nonce(std::string(16, 'x'));
  EXPECT_EQ(a.take(hs.pack(other), back).kind, Answer::Kind::Ignored);
  SecureLink wrong;
  wrong.setKey(Key{1});
  EXPECT_EQ(a.take(wrong.pack(c), back).kind, Answer::Kind::Ignored);
  // A later attempt keeps the cookie and its time grows.
  a.begin(3 * kS);
  const Envelope third = opened(a.copy(3 * kS));
  EXPECT_EQ(third.hello().cookie(), "0123456789abcdef");
  EXPECT_GT(third.hello().attempt_time_us(), second.hello().attempt_time_us());
}

TEST(CookieJar, ValidForItsSourceInItsMinuteAndTheNextOnly) {
  const CookieJar jar, other;
  const std::int64_t t = 1000 * kS;
  const std::string c = jar.make("127.0.0.1:5000", t);
  EXPECT_EQ(c.size(), CookieJar::kBytes);
  EXPECT_TRUE(jar.valid(c, "127.0.0.1:5000", t));
  EXPECT_TRUE(jar.valid(c, "127.0.0.1:5000", t + CookieJar::kPeriodNs));
  EXPECT_FALSE(jar.valid(c, "127.0.0.1:5000", t + 2 * CookieJar::kPeriodNs));
  EXPECT_FALSE(jar.valid(c, "127.0.0.1:5001", t));    // another source
  EXPECT_FALSE(other.valid(c, "127.0.0.1:5000", t));  // another server run
  EXPECT_FALSE(jar.valid("", "127.0.0.1:5000", t));
  EXPECT_FALSE(jar.valid(c.substr(1), "127.0.0.1:5000", t));
}

TEST(RecentHellos, RemembersWithinItsTimeAndItsCapacity) {
  RecentHellos r(2);
  EXPECT_TRUE(r.remember("a", 1, 0));
  EXPECT_TRUE(r.remember("b", 2, 1));
  EXPECT_FALSE(r.remember("c", 3, 2));  // full of nonces still in their time
  EXPECT_EQ(r.find("a", 3).value_or(0), 1u);
  EXPECT_FALSE(r.find("c", 3));
  EXPECT_FALSE(r.find("a", RecentHellos::kKeepNs + 1));  // expired
  EXPECT_TRUE(r.remember("c", 3, RecentHellos::kKeepNs + 2));
  EXPECT_EQ(r.size(), 1u);
}

// Unknown sources cost nothing: each datagram of theirs has a passing id that answers reach;
// adopted, a source keeps one id until it is forgotten.
TEST(UdpServerTransport, UnknownSourcesArePassingAndAdoptedOnesLast) {
  auto server = makeUdpServer("127.0.0.1", 0);
  auto client = makeUdpClient("127.0.0.1", server->port());
  const std::vector<std::uint8_t> ping{1, 2, 3};
  auto idOfNext = [&] {
    client->send(Stream::Control, ping);
    PeerId got = 0;
    for (int k = 0; k < 50 && got == 0; ++k) server->receive(20, [&](auto, PeerId p) { got = p; });
    return got;
  };
  const PeerId a = idOfNext(), b = idOfNext();
  ASSERT_NE(a, 0u);
  EXPECT_NE(a, b);  // passing: a new slot each time
  server->send(b, Stream::Control, ping);
  server->flush();
  ASSERT_TRUE(client->wait(1000));
  std::vector<std::uint8_t> buf(64);
  EXPECT_EQ(client->receive(buf), ping.size());
  const PeerId lasting = server->adopt(b);
  ASSERT_NE(lasting, 0u);
  EXPECT_EQ(server->adopt(lasting), lasting);
  EXPECT_EQ(idOfNext(), lasting);
  EXPECT_EQ(idOfNext(), lasting);
  EXPECT_EQ(server->peerName(lasting).rfind("127.0.0.1:", 0), 0u);
  server->forget(lasting);
  EXPECT_NE(idOfNext(), lasting);
  EXPECT_EQ(server->peerName(lasting), "?");
}
