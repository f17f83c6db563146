// The perceptual deadband coder of the client's poses: a resting hand sends only keep-alives, a
// velocity step goes out at once, a slow drift when it leaves the extrapolation by the threshold,
// the keep-alive never slips, and on random hands every pose held is one the server could have
// guessed within the deadband. No allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <utility>

#include "alloc_counter.h"  // replaces operator new for this binary
#include "ariadne/client/pose_coder.h"

using namespace ariadne::client;
using Vec3 = Eigen::Vector3d;
using Why = PoseCoder::Why;

namespace {
constexpr std::int64_t kPeriod = 4000000;  // 250 Hz, as the client offers them
constexpr double kDt = 4e-3;

PoseCodingConfig deadband() {
  PoseCodingConfig c;
  c.coding = PoseCoding::Deadband;
  c.weber = 0.1;
  c.velocity_floor = 0.01;
  c.drift = 0.002;
  c.keepalive_s = 0.04;
  return c;
}

std::string str(const Vec3& v) {
  std::ostringstream s;
  s.precision(9);
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}
}  // namespace

TEST(PoseCoder, RestingHandSendsOnlyKeepAlives) {
  PoseCoder c(deadband());
  std::mt19937_64 rng(7);
  std::normal_distribution<double> tremor(0.0, 0.001);  // m/s, well inside the floor
  const Vec3 q(0.5, 0.5, 0);
  std::int64_t last = 0;
  int sent = 0;
  for (int k = 0; k < 2500; ++k) {  // 10 s
    const std::int64_t t = 1000000000 + k * kPeriod;
    const double vy = tremor(rng), vx = tremor(rng);  // last coordinate first: test_support.h, draw order
    const Vec3 v(vx, vy, 0);
    const Why w = c.offer(t, t, q + v * 1e-3, v, 3, false);
    if (w == Why::Held) continue;
    ++sent;
    if (k == 0) {
      EXPECT_EQ(w, Why::Forced);  // the first pose always goes
    } else {
      EXPECT_EQ(w, Why::KeepAlive) << "pose " << k << " v " << str(v);
      EXPECT_EQ(t - last, 10 * kPeriod);  // 40 ms: exactly every tenth offer
    }
    last = t;
  }
  EXPECT_EQ(sent, 1 + 2499 / 10);
  EXPECT_EQ(c.count(Why::Held), std::uint64_t(2500 - sent));
  EXPECT_EQ(c.sent(), std::uint64_t(sent));
}

TEST(PoseCoder, VelocityStepGoesOutAtOnceAndSmallChangesStayInTheDeadband) {
  PoseCoder c(deadband());
  std::int64_t t = 1000000000;
  Vec3 q(0.2, 0.2, 0);
  ASSERT_EQ(c.offer(t, t, q, Vec3::Zero(), 1, false), Why::Forced);
  t += kPeriod;
  ASSERT_EQ(c.offer(t, t, q, Vec3::Zero(), 1, false), Why::Held);
  // A step to 5 cm/s: sent on the first offer that sees it.
  Vec3 v(0.05, 0, 0);
  t += kPeriod;
  EXPECT_EQ(c.offer(t, t, q, v, 1, false), Why::Velocity);
  // 8 % faster: within k = 10 % (plus the floor) of the sent 5 cm/s; the hand moves as extrapolated.
  t += kPeriod;
  q += v * kDt;
  EXPECT_EQ(c.offer(t, t, q, v * 1.08, 1, false), Why::Held);
  // 40 % faster is a change the person makes: sent.
  t += kPeriod;
  q += v * kDt;
  EXPECT_EQ(c.offer(t, t, q, v * 1.4, 1, false), Why::Velocity);
  // A turn at the same speed is a change of velocity too.
  t += kPeriod;
  q += v * 1.4 * kDt;
  EXPECT_EQ(c.offer(t, t, q, Vec3(0, 0.07, 0), 1, false), Why::Velocity);
}

TEST(PoseCoder, SlowDriftGoesOutWhenTheExtrapolationErrorPassesTheThreshold) {
  PoseCodingConfig cfg = deadband();
  cfg.keepalive_s = 10;  // nothing else sends
  PoseCoder c(cfg);
  const std::int64_t t0 = 1000000000;
  const Vec3 q0(0.3, 0.3, 0);
  ASSERT_EQ(c.offer(t0, t0, q0, Vec3::Zero(), 1, false), Why::Forced);
  // Creeping at 4.5 mm/s, under the 1 cm/s floor: only the drift can send it, after 2 mm, 0.44 s.
  const Vec3 v(0.0045, 0, 0);
  int sentAt = -1;
  for (int k = 1; k < 500 && sentAt < 0; ++k) {
    const std::int64_t t = t0 + k * kPeriod;
    const Why w = c.offer(t, t, q0 + v * (k * kDt), v, 1, false);
    if (w != Why::Held) {
      EXPECT_EQ(w, Why::Drift);
      sentAt = k;
    }
  }
  EXPECT_EQ(sentAt, 112);  // the first offer beyond 2 mm
  // Sent with its velocity: the same creep is now what the server extrapolates, and holds.
  for (int k = sentAt + 1; k < 1000; ++k) {
    const std::int64_t t = t0 + k * kPeriod;
    ASSERT_EQ(c.offer(t, t, q0 + v * (k * kDt), v, 1, false), Why::Held) << "offer " << k;
  }
}

TEST(PoseCoder, KeepAliveHonouredWhileTheHandMovesAsExtrapolated) {
  PoseCodingConfig cfg = deadband();
  cfg.keepalive_s = 0.05;  // not a whole number of periods: the next offer after 50 ms sends
  PoseCoder c(cfg);
  const Vec3 v(0.03, -0.02, 0), q0(0.1, 0.9, 0);
  std::int64_t last = -1;
  for (int k = 0; k < 1000; ++k) {
    const std::int64_t t = 1000000000 + k * kPeriod;
    const Why w = c.offer(t, t, q0 + v * (k * kDt), v, 2, false);
    if (w == Why::Held) continue;
    if (last >= 0) {
      EXPECT_EQ(w, Why::KeepAlive) << "offer " << k;
      EXPECT_EQ(t - last, 13 * kPeriod) << "offer " << k;  // 52 ms: the first offer at or past 50 ms
    }
    last = t;
  }
}

TEST(PoseCoder, CellChangeForceAndEveryAlwaysSend) {
  PoseCoder c(deadband());
  std::int64_t t = 1000000000;
  const Vec3 q(0.5, 0.5, 0);
  const auto offer = [&](PoseCoder& coder, std::int32_t cell, bool force) {
    t += kPeriod;
    return coder.offer(t, t, q, Vec3::Zero(), cell, force);
  };
  offer(c, 4, false);
  EXPECT_EQ(offer(c, 5, false), Why::Cell);
  EXPECT_EQ(offer(c, 5, false), Why::Held);
  EXPECT_EQ(offer(c, 5, true), Why::Forced);
  // A hand trembling on the boundary of 5 and 4 is no news; a third cell is.
  for (int k = 0; k < 6; ++k) ASSERT_EQ(offer(c, k % 2 ? 5 : 4, false), Why::Held) << k;
  EXPECT_EQ(offer(c, 6, false), Why::Cell);
  EXPECT_EQ(offer(c, 5, false), Why::Held);
  EXPECT_EQ(offer(c, 4, false), Why::Cell);
  PoseCodingConfig every = deadband();
  every.coding = PoseCoding::Every;
  PoseCoder e(every);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(offer(e, 5, false), Why::Every);
  EXPECT_EQ(e.sent(), 100u);
  EXPECT_EQ(e.count(Why::Held), 0u);
}

// Random hands: set off, stop, turn, tremble, change cells. Whatever the coder does, a held pose
// is one the server's last pose accounts for (velocity within the deadband, position within the
// drift of the extrapolation, the same cell), a sent one had its reason, and no gap exceeds the
// keep-alive by more than one offer. A failure names the seed and the offer.
TEST(PoseCoder, RandomHandsKeepTheServerWithinTheDeadband) {
  std::array<std::uint64_t, PoseCoder::kWhys> whys{};
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    // Settings too: a narrow or a wide floor (the wide one leaves the slow changes to the drift),
    // a short or a long keep-alive.
    PoseCodingConfig cfg = deadband();
    cfg.velocity_floor = seed % 2 ? 0.01 : 0.15;
    cfg.keepalive_s = seed % 3 ? 0.04 : 0.25;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    std::normal_distribution<double> noise(0, 0.004);
    std::uniform_int_distribution<int> segment(5, 200);
    PoseCoder c(cfg);
    Vec3 q(0.5, 0.5, 0), intended = Vec3::Zero(), v = Vec3::Zero(), noiseV = Vec3::Zero();
    Vec3 sq = q, sv = v;
    std::int64_t st = 0, sat = 0;
    std::int32_t cell = 0, scell = -1, sbefore = -1;  // the coder's start: no cell (-1) sent
    int left = 0;
    for (int k = 0; k < 5000; ++k) {
      if (--left <= 0) {  // a new intention: rest, or a heading at up to 8 cm/s
        left = segment(rng);
        if (u(rng) < -0.5) {
          intended = Vec3::Zero();
        } else {
          const double iy = u(rng), ix = u(rng);  // last coordinate first: draw order
          intended = Vec3(ix, iy, 0) * 0.08;
        }
      }
      if (u(rng) > 0.98) cell += u(rng) > -0.3 ? 1 : -1;  // on, and sometimes back
      const double ny = noise(rng), nx = noise(rng);      // last coordinate first: draw order
      noiseV += (Vec3(nx, ny, 0) - noiseV) * 0.05;        // low-pass motor noise
      v += (intended - v) * 0.1 + noiseV * 0.1;
      q += v * kDt;
      const std::int64_t t = 1000000000 + k * kPeriod;
      const bool force = u(rng) > 0.995;
      const Why w = c.offer(t, t, q, v, cell, force);
      const Vec3 pred = sq + sv * (double(t - st) * 1e-9);
      const double dv = (v - sv).norm(), band = cfg.weber * sv.norm() + cfg.velocity_floor, dq = (q - pred).norm();
      const double gap = double(t - sat) * 1e-9;
      const auto at = [&] {  // only built when an assertion fails
        std::ostringstream s;
        s << "seed " << seed << " (floor " << cfg.velocity_floor << ", keep-alive " << cfg.keepalive_s << " s) offer "
          << k << ": q " << str(q) << " v " << str(v) << " cell " << cell << " force " << force << "; last sent q "
          << str(sq) << " v " << str(sv) << " cell " << scell << " before " << sbefore << " at offer "
          << (st - 1000000000) / kPeriod << "; |dv| " << dv << " band " << band << " |dq| " << dq << " why "
          << PoseCoder::toString(w);
        return s.str();
      };
      if (k > 0) {
        if (w == Why::Held) {
          ASSERT_FALSE(force) << at();
          ASSERT_TRUE(cell == scell || cell == sbefore) << at();
          ASSERT_LE(dv, band) << at();
          ASSERT_LE(dq, cfg.drift) << at();
          ASSERT_LT(gap, cfg.keepalive_s) << at();
        }
        if (w == Why::Velocity) {
          ASSERT_GT(dv, band) << at();
        } else if (w == Why::Drift) {
          ASSERT_GT(dq, cfg.drift) << at();
        } else if (w == Why::KeepAlive) {
          ASSERT_LE(gap, cfg.keepalive_s + kDt + 1e-12) << at();
        } else if (w == Why::Cell) {
          ASSERT_TRUE(cell != scell && cell != sbefore) << at();
        }
      }
      if (w != Why::Held) {
        sq = q;
        sv = v;
        st = sat = t;
        if (cell != scell) sbefore = std::exchange(scell, cell);
      }
    }
    for (std::size_t k = 0; k < PoseCoder::kWhys; ++k) whys[k] += c.count(Why(k));
  }
  // The hands were varied enough to try every part of the rule.
  for (std::size_t k = 0; k < PoseCoder::kWhys; ++k)
    EXPECT_TRUE(Why(k) == Why::Every || whys[k] > 0) << PoseCoder::toString(Why(k)) << " never sent";
}

// The network thread offers 250 poses a second: the decision is arithmetic only.
TEST(PoseCoder, OfferNeverAllocates) {
  PoseCoder c(deadband());
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 10000; ++k) {
    const std::int64_t t = 1000000000 + k * kPeriod;
    c.offer(t, t, Vec3(0.5 + 1e-5 * k, 0.5, 0), Vec3(std::sin(k * 0.01) * 0.05, 0, 0), k / 300, k % 777 == 0);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(c.count(Why::Held), 0u);
}

TEST(PoseCoder, BadSettingsAreRefusedByName) {
  EXPECT_EQ(poseCodingOf("every"), PoseCoding::Every);
  EXPECT_EQ(poseCodingOf("deadband"), PoseCoding::Deadband);
  EXPECT_THROW(poseCodingOf("sometimes"), std::invalid_argument);
  const auto refused = [](auto change, const std::string& flag) {
    PoseCodingConfig c;
    change(c);
    try {
      c.check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what()).find(flag) != std::string::npos;
    }
    return false;
  };
  EXPECT_TRUE(refused([](PoseCodingConfig& c) { c.weber = -0.1; }, "--deadband-weber"));
  EXPECT_TRUE(refused([](PoseCodingConfig& c) { c.weber = NAN; }, "--deadband-weber"));
  EXPECT_TRUE(refused([](PoseCodingConfig& c) { c.velocity_floor = -1; }, "--deadband-floor"));
  EXPECT_TRUE(refused([](PoseCodingConfig& c) { c.drift = INFINITY; }, "--deadband-drift"));
  EXPECT_TRUE(refused([](PoseCodingConfig& c) { c.keepalive_s = 0; }, "--keepalive-ms"));
  EXPECT_TRUE(refused([](PoseCodingConfig& c) { c.keepalive_s = 2; }, "--keepalive-ms"));
  EXPECT_NO_THROW(PoseCodingConfig{}.check());
}
