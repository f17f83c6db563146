// The client's real-time hand-overs: the triple buffer always yields the newest published value
// and never a torn one, the watchdog fades within its configured time and comes back, and the
// session recorder takes the loop's ticks without allocating or waiting.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>

#include "alloc_counter.h"  // replaces operator new for this binary
#include "ariadne/haptic/triple_buffer.h"
#include "ariadne/client/watchdog.h"
#include "session_header.h"
#include "session_recorder.h"
#include "test_support.h"

using namespace ariadne::haptic;
using namespace ariadne::client;

TEST(TripleBuffer, ReaderGetsTheNewestPublishedValue) {
  TripleBuffer<int> b;
  EXPECT_FALSE(b.update());
  b.back() = 1;
  b.publish();
  b.back() = 2;
  b.publish();  // 1 was never read: 2 replaces it
  EXPECT_TRUE(b.update());
  EXPECT_EQ(b.front(), 2);
  EXPECT_FALSE(b.update());
  EXPECT_EQ(b.front(), 2);
  b.back() = 3;
  b.publish();
  EXPECT_TRUE(b.update());
  EXPECT_EQ(b.front(), 3);
}

TEST(TripleBuffer, ConcurrentWriterNeverTearsAValueAndReaderSeesItRise) {
  struct Pair {
    long a = 0, b = 0;  // written together: a reader must see a == b
  };
  TripleBuffer<Pair> buf;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (long k = 1; k <= 200000; ++k) {
      buf.back().a = k;
      buf.back().b = k;
      buf.publish();
    }
    done = true;
  });
  long last = 0, reads = 0;
  g_allocations = 0;
  g_counting = true;
  for (;;) {
    const bool finished = done.load();  // read first: the writer's last publish comes before it
    if (buf.update()) {
      const Pair& p = buf.front();
      ASSERT_EQ(p.a, p.b);
      ASSERT_GT(p.a, last);  // strictly newer each time
      last = p.a;
      ++reads;
    } else if (finished) {
      break;
    }
  }
  g_counting = false;
  writer.join();
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(last, 200000);
  EXPECT_GT(reads, 0);
}

TEST(Watchdog, FadesWithinItsTimeAddsDampingAndReturns) {
  LinkWatchdog w;
  WatchdogConfig c;
  c.timeout_s = 0.1;
  c.fade_s = 0.3;
  c.return_s = 0.2;
  c.damping = 4.0;
  w.configure(c);
  const std::int64_t ms = 1000000;
  std::int64_t t = 1000 * ms;
  w.heard(t);
  for (int k = 0; k < 100; ++k) w.update(t += ms, 1e-3);  // 100 ms: at the timeout, still up
  EXPECT_EQ(w.gain(), 1.0);
  EXPECT_EQ(w.damping(), 0.0);
  int ticks = 0;
  while (w.gain() > 0 && ticks < 10000) {
    w.update(t += ms, 1e-3);
    ++ticks;
  }
  EXPECT_LE(ticks, 302);  // one past the timeout, then 300 ticks of fade
  EXPECT_EQ(w.fades(), 1u);
  EXPECT_NEAR(w.longestFade(), 0.3, 2e-3);
  EXPECT_DOUBLE_EQ(w.damping(), 4.0);
  // Link back: gain returns over return_s, smoothly (no step larger than one tick's share).
  w.heard(t);
  double prev = w.gain();
  for (int k = 0; k < 200; ++k) {
    w.heard(t);  // datagrams keep coming
    const double g = w.update(t += ms, 1e-3);
    EXPECT_LE(g - prev, 1e-3 / 0.2 + 1e-12);
    prev = g;
  }
  EXPECT_DOUBLE_EQ(w.gain(), 1.0);
  EXPECT_EQ(w.fades(), 1u);
}

// A loop that misses deadlines (an overrun skips ticks) must not stretch the fade: the guidance is
// gone timeout + fade after the last datagram, on the clock.
TEST(Watchdog, FadeKeepsToTheClockWhenTicksAreSkipped) {
  LinkWatchdog w;
  WatchdogConfig c;
  c.timeout_s = 0.1;
  c.fade_s = 0.3;
  w.configure(c);
  const std::int64_t ms = 1000000;
  const std::int64_t heard = 1000 * ms;
  w.heard(heard);
  std::int64_t t = heard;
  w.update(t, 1e-3);
  // Ticks 1 ms apart, but every tenth one 20 ms late (19 deadlines skipped each time).
  int k = 0;
  while (w.gain() > 0 && t < heard + 2000 * ms) {
    t += (++k % 10 == 0) ? 20 * ms : ms;
    w.update(t, 1e-3);
  }
  EXPECT_EQ(w.gain(), 0.0);
  EXPECT_LE(double(t - heard) * 1e-9, 0.1 + 0.3 + 0.021) << "the fade stretched with the skipped ticks";
  EXPECT_GE(double(t - heard) * 1e-9, 0.1 + 0.3 - 1e-9);
  EXPECT_LE(w.longestSilenceToZero(), 0.1 + 0.3 + 0.021);
}

// A static world: a cached window stays true however long the link is silent, so the guidance
// goes on while the user is inside it, fades (reason out-of-cache) once the user leaves it, and
// returns when the user is back in it, the link still silent.
TEST(Watchdog, StaticWorldFadesOnlyWhenTheUserLeavesTheCache) {
  LinkWatchdog w;
  WatchdogConfig c;
  c.timeout_s = 0.1;
  c.fade_s = 0.2;
  c.return_s = 0.1;
  w.configure(c);
  w.setStaticWorld(true);
  const std::int64_t ms = 1000000;
  std::int64_t t = 1000 * ms;
  w.heard(t);
  for (int k = 0; k < 3000; ++k) w.update(t += ms, 1e-3, true);  // 3 s of silence inside the cache
  EXPECT_EQ(w.gain(), 1.0);
  EXPECT_FALSE(w.linkUp());
  EXPECT_EQ(w.fades(), 0u);
  EXPECT_EQ(w.reason(), FadeReason::None);
  for (int k = 0; k < 100; ++k) w.update(t += ms, 1e-3, false);  // left it: 0.1 s of fade
  EXPECT_NEAR(w.gain(), 0.5, 0.01);
  EXPECT_EQ(w.reason(), FadeReason::OutOfCache);
  EXPECT_EQ(w.fades(FadeReason::OutOfCache), 1u);
  EXPECT_EQ(w.fades(FadeReason::StaleModel), 0u);
  for (int k = 0; k < 100; ++k) w.update(t += ms, 1e-3, true);  // back in it
  EXPECT_DOUBLE_EQ(w.gain(), 1.0);
  EXPECT_EQ(w.reason(), FadeReason::None);
  // With the link up, leaving the cache fades nothing: the next window is on its way.
  w.heard(t);
  for (int k = 0; k < 50; ++k) w.update(t += ms, 1e-3, false);
  EXPECT_EQ(w.gain(), 1.0);
  EXPECT_EQ(w.fades(), 1u);
}

// A world that may move: the model's age is the silence plus half the round trip, so a far
// server's window goes stale sooner after the last datagram; leaving the cache alone fades
// nothing while the model is fresh.
TEST(Watchdog, MovingWorldCountsHalfTheRoundTripIntoTheModelsAge) {
  LinkWatchdog w;
  WatchdogConfig c;
  c.timeout_s = 0.1;
  c.fade_s = 0.3;
  w.configure(c);
  w.setRoundTrip(0.12);  // the model was 60 ms old when it came
  const std::int64_t ms = 1000000;
  std::int64_t t = 1000 * ms;
  w.heard(t);
  int ticks = 0;
  while (w.gain() == 1.0 && ticks < 1000) {
    w.update(t += ms, 1e-3, false);
    ++ticks;
  }
  EXPECT_NEAR(ticks, 41, 1) << "stale once silence + 60 ms passed 100 ms";
  EXPECT_EQ(w.reason(), FadeReason::StaleModel);
  EXPECT_EQ(w.fades(FadeReason::StaleModel), 1u);
}

TEST(Watchdog, NeverHeardMeansNoGuidance) {
  LinkWatchdog w;
  w.configure(WatchdogConfig{});
  for (int k = 0; k < 1000; ++k) w.update(std::int64_t(k) * 1000000, 1e-3);
  EXPECT_EQ(w.gain(), 0.0);
}

// The counting replacements cover the nothrow forms too (FCL builds its meshes with them): each is
// counted, and its delete pairs with it. Under ASan, before they were replaced, the sanitizer's own
// nothrow new[] met our free() and reported alloc-dealloc-mismatch (hole3d's mesh).
TEST(AllocCounter, NothrowAllocationsAreCountedAndFreedByTheSameReplacement) {
  g_allocations = 0;
  g_counting = true;
  int* many = new (std::nothrow) int[16];
  int* one = new (std::nothrow) int(3);
  g_counting = false;
  asm volatile("" : : "g"(many), "g"(one) : "memory");  // kept: the pair may not be optimised away
  ASSERT_NE(many, nullptr);
  ASSERT_NE(one, nullptr);
  many[15] = *one;
  EXPECT_EQ(many[15], 3);
  delete[] many;
  delete one;
  EXPECT_EQ(g_allocations.load(), 2);
}

// The loop's side of --record: a tick is a copy into the ring, no allocation; with the writer
// not running, a full ring drops ticks and counts them; what was taken is written back in order
// with the end record counting both.
TEST(SessionRecorder, TheLoopHandsOverTicksWithoutAllocatingAndAFullRingDropsAndCounts) {
  const std::string path = (ariadne::test::tempDir() / "recorder.rec").string();
  const std::uint64_t more = 100;
  {
    SessionRecorder rec(path, {{"format", 1}});
    std::uint64_t n = 0;
    session::TickRecord r;
    g_allocations = 0;
    g_counting = true;
    for (; n < (std::uint64_t(1) << 15) + more; ++n) {
      r.tick = n;
      r.f = Eigen::Vector3d(double(n), 0, 0);
      rec.tick(r);
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0);
    EXPECT_EQ(rec.dropped(), more);
  }  // stopped: the ring written, then the end record
  std::ifstream in(path, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(in), {}};
  ASSERT_EQ(bytes.substr(0, session::kMagic.size()), session::kMagic);
  std::size_t at = session::kMagic.size();
  std::uint64_t next = 0, ended = 0, lost = 0;
  while (at + 5 <= bytes.size()) {
    std::uint32_t len;
    std::memcpy(&len, bytes.data() + at + 1, 4);
    session::Reader payload(std::string_view(bytes).substr(at + 5, len));
    if (bytes[at] == char(session::Type::Ticks)) {
      const std::uint32_t count = payload.u32("count");
      for (std::uint32_t k = 0; k < count; ++k) {
        const session::TickRecord r = payload.tick();
        ASSERT_EQ(r.tick, next);
        ASSERT_EQ(r.f.x(), double(next));
        ++next;
      }
    }
    if (bytes[at] == char(session::Type::End)) {
      ended = payload.u64("ticks");
      lost = payload.u64("dropped");
    }
    at += 5 + len;
  }
  EXPECT_EQ(at, bytes.size());
  EXPECT_EQ(next, std::uint64_t(1) << 15);
  EXPECT_EQ(ended, next);
  EXPECT_EQ(lost, more);
}

// A record's header names what it lacks or holds wrongly, by key.
TEST(SessionRecorder, AHeaderThatCannotBeReplayedNamesTheKey) {
  ClientConfig cfg;
  ariadne::Scene scene;
  scene.name = "s";
  ariadne::guidance::WorkspaceMapping mapping;
  ariadne::DeviceCapabilities caps;
  const std::string file = "s.xml", sha = "\x01\xff";
  const nlohmann::json good = recordHeader({cfg, scene, file, sha, mapping, caps, 7});
  const RecordedSetup back = parseRecordHeader(good);
  EXPECT_EQ(back.scene_sha, "01ff");
  EXPECT_EQ(back.session, 7u);
  EXPECT_EQ(back.caps.max_force, caps.max_force);
  auto errorOf = [](const nlohmann::json& j) {
    try {
      parseRecordHeader(j);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json j = good;
  j.erase("mapping");
  EXPECT_NE(errorOf(j).find("'mapping'"), std::string::npos) << errorOf(j);
  j = good;
  j["device"]["max_force"] = "strong";
  EXPECT_NE(errorOf(j).find("'device.max_force' is not a number"), std::string::npos) << errorOf(j);
  j = good;
  j["method"] = "magnets";
  EXPECT_NE(errorOf(j).find("magnets"), std::string::npos) << errorOf(j);
  j = good;
  j["format"] = 2;
  EXPECT_NE(errorOf(j).find("format 2"), std::string::npos) << errorOf(j);
}
