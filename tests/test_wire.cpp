// The wire protocol: the schema round-trips, datagrams are sealed and opened with HMAC-SHA256,
// forged, short and oversized ones are told apart, replays are caught, key files are checked.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "ariadne.pb.h"
#include "ariadne/common/error.h"
#include "ariadne/proto/frame.h"
#include "test_support.h"

using namespace ariadne;
using namespace ariadne::wire;

namespace {
std::vector<std::uint8_t> bytesOf(const Envelope& e) {
  std::vector<std::uint8_t> d(e.ByteSizeLong());
  e.SerializeToArray(d.data(), int(d.size()));
  return d;
}
Key keyOf(std::uint8_t b) {
  Key k;
  k.fill(b);
  return k;
}
}  // namespace

TEST(Wire, EnvelopeRoundTripsWithVersionAndBody) {
  Envelope e;
  e.set_protocol_version(kProtocolVersion);
  e.set_session_id(77);
  e.set_seq(5);
  auto* p = e.mutable_pose();
  p->set_device_time_ns(123456789);
  p->mutable_position()->set_x(0.25);
  p->set_cell(-1);
  const auto d = bytesOf(e);
  Envelope back;
  ASSERT_TRUE(back.ParseFromArray(d.data(), int(d.size())));
  EXPECT_EQ(back.protocol_version(), kProtocolVersion);
  EXPECT_EQ(back.body_case(), Envelope::kPose);
  EXPECT_EQ(back.pose().position().x(), 0.25);
  EXPECT_EQ(back.pose().cell(), -1);
}

TEST(Wire, SealedDatagramOpensAndAnyChangeIsForged) {
  Envelope e;
  e.set_seq(1);
  e.mutable_heartbeat()->set_device_time_ns(42);
  auto d = bytesOf(e);
  const std::size_t n = d.size();
  seal(d, keyOf(1));
  ASSERT_EQ(d.size(), n + kTagBytes);
  std::span<const std::uint8_t> payload;
  ASSERT_EQ(open(d, keyOf(1), payload), FrameStatus::Ok);
  EXPECT_EQ(payload.size(), n);
  EXPECT_EQ(open(d, keyOf(2), payload), FrameStatus::Forged);  // another key
  std::mt19937 rng(3);
  for (int k = 0; k < 200; ++k) {  // flip one random bit anywhere, envelope or tag
    auto f = d;
    const std::size_t byte = rng() % f.size();
    f[byte] ^= std::uint8_t(1u << (rng() % 8));
    SCOPED_TRACE("flipped byte " + std::to_string(byte));
    ASSERT_EQ(open(f, keyOf(1), payload), FrameStatus::Forged);
  }
}

TEST(Wire, OversizedShortAndInsecureDatagrams) {
  std::vector<std::uint8_t> big(kMaxDatagram + 1, 0);
  std::span<const std::uint8_t> payload;
  EXPECT_EQ(open(big, keyOf(1), payload), FrameStatus::Oversized);
  EXPECT_EQ(open(big, std::nullopt, payload), FrameStatus::Oversized);
  std::vector<std::uint8_t> tiny(kTagBytes, 0);
  EXPECT_EQ(open(tiny, keyOf(1), payload), FrameStatus::TooShort);
  std::vector<std::uint8_t> plain = {1, 2, 3};
  seal(plain, std::nullopt);  // insecure: no tag
  ASSERT_EQ(plain.size(), 3u);
  EXPECT_EQ(open(plain, std::nullopt, payload), FrameStatus::Ok);
  EXPECT_EQ(payload.size(), 3u);
}

TEST(Wire, ReplayWindowAcceptsEachSequenceOnceAgainstAReference) {
  std::mt19937_64 rng(9);
  for (int round = 0; round < 50; ++round) {
    ReplayWindow w;
    std::set<std::uint64_t> seen;
    std::uint64_t highest = 0;
    bool any = false;
    for (int k = 0; k < 500; ++k) {
      // Mostly forward, sometimes late, sometimes a repeat.
      std::uint64_t seq = highest + (rng() % 4);
      if (rng() % 5 == 0 && highest > 70) seq = highest - (rng() % 80);
      const bool fresh = !seen.count(seq) && (!any || seq > highest || highest - seq < 64);
      SCOPED_TRACE("round " + std::to_string(round) + " seq " + std::to_string(seq) + " highest " + std::to_string(highest));
      ASSERT_EQ(w.accept(seq), fresh);
      if (fresh) {
        seen.insert(seq);
        if (!any || seq > highest) highest = seq;
        any = true;
      }
    }
  }
}

TEST(Wire, SessionKeyDependsOnBothNonces) {
  const Key psk = keyOf(7);
  const auto a = randomNonce(), b = randomNonce();
  EXPECT_NE(a, b);
  EXPECT_EQ(sessionKey(psk, a, b), sessionKey(psk, a, b));
  EXPECT_NE(sessionKey(psk, a, b), sessionKey(psk, b, a));
  EXPECT_NE(sessionKey(psk, a, b), sessionKey(keyOf(8), a, b));
}

TEST(Wire, KeyFilesAreCheckedWithFileAndLine) {
  const std::string good = test::writeFile("key_good", std::string(64, 'a') + "\n");
  EXPECT_NO_THROW(loadKeyFile(good));
  EXPECT_EQ(loadKeyFile(good), loadKeyFile(good));
  const std::string bad = test::writeFile("key_bad", "not hex at all\n");
  try {
    loadKeyFile(bad);
    FAIL() << "accepted a key that is not hex";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("key_bad:1"), std::string::npos) << e.what();
  }
  const std::string two = test::writeFile("key_two", std::string(64, 'b') + "\nextra\n");
  EXPECT_THROW(loadKeyFile(two), InputError);
  EXPECT_THROW(loadKeyFile((test::tempDir() / "missing_key").string()), InputError);
  EXPECT_FALSE(parseHex("abc").has_value());          // odd length
  EXPECT_FALSE(parseHex(std::string(30, 'a')).has_value());  // too short: 15 bytes
}
