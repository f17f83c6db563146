// The wire protocol: the schema round-trips, datagrams are sealed and opened with HMAC-SHA256,
// forged, short and oversized ones are told apart, replays are caught, key files are checked,
// and channel windows are chunked into datagrams and reassembled into the model they came from.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/common/error.h"
#include "ariadne/common/input_file.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/wire/channel_codec.h"
#include "ariadne/wire/convert.h"
#include "ariadne/wire/frame.h"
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
    constexpr std::uint64_t kSize = ReplayWindow::kSize;
    for (int k = 0; k < 3000; ++k) {
      // Mostly forward, sometimes late (within the window and just beyond it), sometimes a
      // repeat, now and then a jump past the whole ring.
      std::uint64_t seq = highest + (rng() % 4);
      if (rng() % 5 == 0 && highest > kSize + 100) seq = highest - (rng() % (kSize + 100));
      if (rng() % 200 == 0) seq = highest + 64 * ReplayWindow::kWords + (rng() % 3000);
      const bool fresh = !seen.count(seq) && (!any || seq > highest || highest - seq < kSize);
      SCOPED_TRACE("round " + std::to_string(round) + " seq " + std::to_string(seq) + " highest " +
                   std::to_string(highest));
      ASSERT_EQ(w.accept(seq), fresh);
      if (fresh) {
        seen.insert(seq);
        if (!any || seq > highest) highest = seq;
        any = true;
      }
    }
  }
}

// A long link with jitter delivers out of order: every datagram reordered within the window
// is taken once, and each again is a replay.
TEST(Wire, ReplayWindowTakesADeeplyReorderedStreamOnceEach) {
  std::mt19937_64 rng(3);
  std::vector<std::uint64_t> seqs(20000);
  for (std::size_t k = 0; k < seqs.size(); ++k) seqs[k] = 1 + k;
  // Shuffled within blocks a little narrower than the window: none is kSize behind the newest.
  const std::size_t block = ReplayWindow::kSize / 2;
  for (std::size_t b = 0; b < seqs.size(); b += block)
    std::shuffle(seqs.begin() + std::ptrdiff_t(b), seqs.begin() + std::ptrdiff_t(std::min(b + block, seqs.size())),
                 rng);
  ReplayWindow w;
  for (std::size_t k = 0; k < seqs.size(); ++k) {
    ASSERT_TRUE(w.accept(seqs[k])) << "datagram " << k << " (sequence " << seqs[k] << ")";
    if (k >= 10) {
      ASSERT_FALSE(w.accept(seqs[k - 10])) << "replay of sequence " << seqs[k - 10];
    }
  }
  // The edge, with numbers never sent: kSize below the highest is out, one less is in.
  ReplayWindow e;
  ASSERT_TRUE(e.accept(100000));
  EXPECT_FALSE(e.accept(100000 - ReplayWindow::kSize)) << "below the window";
  EXPECT_TRUE(e.accept(100000 - ReplayWindow::kSize + 1)) << "the window's last";
  EXPECT_FALSE(e.accept(100000 - ReplayWindow::kSize + 1)) << "again";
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
  EXPECT_FALSE(parseHex("abc").has_value());                 // odd length
  EXPECT_FALSE(parseHex(std::string(30, 'a')).has_value());  // too short: 15 bytes
}

TEST(Wire, KeyFilesOthersCanReadAreRefusedWithTheFix) {
  namespace fs = std::filesystem;
  const std::string key = test::writeFile("key_mode", std::string(64, 'c') + "\n");
  EXPECT_NO_THROW(loadKeyFile(key));  // 0600
  for (const fs::perms p : {fs::perms::group_read, fs::perms::others_read, fs::perms::others_write}) {
    fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write | p);
    try {
      loadKeyFile(key);
      ADD_FAILURE() << "accepted a key file of mode " << std::oct << unsigned(fs::status(key).permissions());
    } catch (const InputError& e) {
      EXPECT_NE(e.message().find("are too open"), std::string::npos) << e.what();
      EXPECT_NE(e.message().find("chmod 600 " + key), std::string::npos) << e.what();
    }
  }
  fs::permissions(key, fs::perms(0666));
  try {
    loadKeyFile(key);
    ADD_FAILURE() << "accepted a key file of mode 0666";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              key + ": permissions 0666 are too open (group or others may read or change the key); chmod 600 " + key);
  }
  fs::permissions(key, fs::perms(0400));
  EXPECT_NO_THROW(loadKeyFile(key));
}

TEST(Wire, KeyFilesMustBeSmallRegularFiles) {
  const std::string dir = (test::tempDir() / "key_dir").string();
  std::filesystem::create_directories(dir);
  try {
    loadKeyFile(dir);
    ADD_FAILURE() << "accepted a directory as key file";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": not a regular file (a directory)");
  }
  EXPECT_THROW(loadKeyFile("/dev/zero"), InputError);
  const std::string big = test::writeFile("key_big", std::string(64, 'd') + "\n" + std::string(5000, ' '));
  try {
    loadKeyFile(big);
    ADD_FAILURE() << "accepted a 5 kB key file";
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("the limit for key files is 4096 bytes"), std::string::npos) << e.what();
  }
}

TEST(Wire, SceneHashIsStreamedAndBounded) {
  // SHA-256 of "abc" (FIPS 180-2), and of a file larger than one read.
  const std::string abc = test::writeFile("hash_abc", "abc");
  const std::string h = sha256File(abc);
  ASSERT_EQ(h.size(), 32u);
  EXPECT_EQ(static_cast<unsigned char>(h[0]), 0xbau);
  EXPECT_EQ(static_cast<unsigned char>(h[31]), 0xadu);
  const std::string big = test::writeFile("hash_big", std::string(200000, 'x'));
  EXPECT_EQ(sha256File(big), sha256File(big));
  EXPECT_NE(sha256File(big), h);
  EXPECT_THROW(sha256File(test::tempDir().string()), InputError);
  EXPECT_THROW(sha256File((test::tempDir() / "missing_scene.xml").string()), InputError);
  std::filesystem::resize_file(big, kMaxSceneBytes + 1);
  EXPECT_THROW(sha256File(big), InputError);
}

// --- channel windows on the wire ---

TEST(WireWindow, ChunksFitADatagramAndReassembleInAnyOrder) {
  Scene scene = loadScene(std::string(ARIADNE_SCENE_DIR) + "/maze2d.xml");
  planner::KauthamPlanner P(scene);
  ASSERT_EQ(P.solve(), planner::PlanStatus::Solved);
  const guidance::CellModel model = planner::makeCellModel(P);
  // The channel and its neighbours: a few hundred cells, many datagrams.
  std::set<std::int32_t> window;
  for (std::int32_t c : P.channel()) {
    window.insert(c);
    for (std::int32_t j : model.neighbours(c)) window.insert(j);
  }
  const std::vector<std::int32_t> ids(window.begin(), window.end());
  const auto chunks = encodeWindow(model, ids, WindowInfo{9, 3, 1, P.channel().front(), std::nullopt, std::nullopt});
  ASSERT_GT(chunks.size(), 3u);
  std::vector<ChannelUpdate> wire;
  for (const auto& e : chunks) {
    auto d = bytesOf(e);
    seal(d, keyOf(4));
    ASSERT_LE(d.size(), kMaxDatagram);
    std::span<const std::uint8_t> payload;
    ASSERT_EQ(open(d, keyOf(4), payload), FrameStatus::Ok);
    Envelope back;
    ASSERT_TRUE(back.ParseFromArray(payload.data(), int(payload.size())));
    wire.push_back(back.channel());
  }
  std::mt19937 rng(5);
  auto shuffled = wire;
  shuffled.insert(shuffled.end(), wire.begin(), wire.begin() + 2);  // duplicates
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  WindowAssembler a(model.dim, model.lo, model.hi);
  int completes = 0, duplicates = 0;
  for (const auto& u : shuffled) {
    const auto r = a.add(u);
    completes += r == WindowAssembler::Result::Complete;
    duplicates += r == WindowAssembler::Result::Duplicate;
  }
  EXPECT_EQ(completes, 1);
  EXPECT_EQ(duplicates, 2);
  ASSERT_TRUE(a.complete());
  std::vector<std::int32_t> global;
  const guidance::CellModel m = a.build(&global);
  ASSERT_EQ(m.size(), ids.size());
  for (std::size_t i = 0; i < m.size(); ++i) {
    const Cell& want = model.cells[std::size_t(global[i])];
    EXPECT_EQ(m.cells[i].centre, want.centre);
    EXPECT_EQ(m.cells[i].potential, want.potential);
    EXPECT_EQ(m.cells[i].cls, want.cls);
    // Adjacency: exactly the model's neighbours that are in the window.
    std::set<std::int32_t> got, expect;
    for (std::int32_t j : m.neighbours(std::int32_t(i))) got.insert(global[std::size_t(j)]);
    for (std::int32_t j : model.neighbours(global[i]))
      if (window.count(j)) expect.insert(j);
    EXPECT_EQ(got, expect) << "cell " << global[i];
  }
  ASSERT_GE(m.goal_cell, 0);
  EXPECT_EQ(global[std::size_t(m.goal_cell)], model.goal_cell);
  // The next cell by eq. 6 agrees wherever the model's choice lies in the window.
  for (std::size_t i = 0; i < m.size(); ++i) {
    const std::int32_t n = model.nextCell(global[i]);
    if (n >= 0 && window.count(n) && m.cells[i].cls != ariadne::CellClass::Obstacle) {
      const std::int32_t local = m.nextCell(std::int32_t(i));
      ASSERT_GE(local, 0);
      EXPECT_EQ(global[std::size_t(local)], n);
    }
  }
}

TEST(WireWindow, StaleNewerAndMalformedChunks) {
  WindowAssembler a(2, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  ChannelUpdate u;
  u.set_epoch(2);
  u.set_window(5);
  u.set_chunks(2);
  u.set_chunk(0);
  EXPECT_EQ(a.add(u), WindowAssembler::Result::Added);
  ChannelUpdate old = u;
  old.set_window(4);
  EXPECT_EQ(a.add(old), WindowAssembler::Result::Added);  // reordered: collected beside the newer one
  ChannelUpdate older = u;
  older.set_window(3);
  EXPECT_EQ(a.add(older), WindowAssembler::Result::Stale);  // two newer ones in collection
  ChannelUpdate bad = u;
  bad.set_chunk(2);
  EXPECT_EQ(a.add(bad), WindowAssembler::Result::Malformed);
  EXPECT_THROW(a.build(), std::logic_error);
  ChannelUpdate next = u;
  next.set_epoch(3);
  next.set_window(0);
  next.set_chunks(1);
  EXPECT_EQ(a.add(next), WindowAssembler::Result::Complete);  // a newer epoch takes the older slot
  EXPECT_EQ(a.epoch(), 3u);
  EXPECT_EQ(a.add(u), WindowAssembler::Result::Stale);  // older than the window completed
  EXPECT_EQ(a.add(next), WindowAssembler::Result::Duplicate);
}

// On a link with jitter the chunks of consecutive windows arrive interleaved: both complete, in
// whichever order their last chunks come, and an older one completing after a newer is stale.
TEST(WireWindow, InterleavedChunksOfTwoWindowsBothComplete) {
  WindowAssembler a(2, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  auto chunk = [](std::uint64_t window, std::uint32_t k) {
    ChannelUpdate u;
    u.set_epoch(1);
    u.set_window(window);
    u.set_chunks(3);
    u.set_chunk(k);
    u.set_current_cell(std::int32_t(window));
    return u;
  };
  using R = WindowAssembler::Result;
  EXPECT_EQ(a.add(chunk(7, 0)), R::Added);
  EXPECT_EQ(a.add(chunk(8, 0)), R::Added);
  EXPECT_EQ(a.add(chunk(7, 1)), R::Added);
  EXPECT_EQ(a.add(chunk(8, 1)), R::Added);
  EXPECT_EQ(a.add(chunk(7, 2)), R::Complete);
  EXPECT_EQ(a.window(), 7u);
  EXPECT_EQ(a.currentCell(), 7);
  EXPECT_EQ(a.add(chunk(8, 2)), R::Complete);
  EXPECT_EQ(a.window(), 8u);
  EXPECT_EQ(a.currentCell(), 8);
  EXPECT_EQ(a.add(chunk(7, 0)), R::Stale);
  // The newer one first: the older, still missing a chunk, is then of no use. While the next
  // collects, the completed window stays readable; a third window takes its slot.
  EXPECT_EQ(a.add(chunk(9, 0)), R::Added);
  EXPECT_TRUE(a.complete());
  EXPECT_EQ(a.window(), 8u);
  EXPECT_EQ(a.add(chunk(10, 0)), R::Added);
  EXPECT_FALSE(a.complete());
  EXPECT_THROW(a.build(), std::logic_error);
  EXPECT_EQ(a.add(chunk(10, 1)), R::Added);
  EXPECT_EQ(a.add(chunk(10, 2)), R::Complete);
  EXPECT_EQ(a.add(chunk(9, 1)), R::Stale);
  EXPECT_EQ(a.window(), 10u);
}

// Found with tests/fuzz/fuzz_window: an obstacle pose whose quaternion had an infinite component
// normalised to a NaN rotation, and one of components near 1e-161 (whose squares are denormal) to a
// matrix that was no rotation; the client would have put either into its collision world. A
// quaternion that is not finite, or zero, now reads as no rotation; any other as its rotation.
TEST(WireWindow, MovedObstaclesAlwaysCarryARotation) {
  WindowAssembler a(2, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  ChannelUpdate u;
  u.set_epoch(1);
  u.set_chunks(1);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  using Q = std::array<double, 4>;  // x y z w
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d halfTurnX = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d quarterZ = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::vector<std::pair<Q, Eigen::Matrix3d>> cases{
      {{0, 0, 0, inf}, I},
      {{inf, 0, 0, 1}, I},
      {{nan, 0, 0, 1}, I},
      {{0, 0, 0, 0}, I},
      {{-1.5057677481385928e-161, 0, 0, 0}, halfTurnX},  // the fuzzer's
      {{0, 0, 1e-170, 1e-170}, quarterZ},
      {{0, 0, 1e200, 1e200}, quarterZ},
      {{0, 0, std::sin(0.15), std::cos(0.15)}, Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix()}};
  for (const auto& [q, R] : cases) {
    auto* o = u.add_obstacles();
    o->set_qx(q[0]), o->set_qy(q[1]), o->set_qz(q[2]), o->set_qw(q[3]);
  }
  ASSERT_EQ(a.add(u), WindowAssembler::Result::Complete);
  const auto moved = a.movedObstacles();
  ASSERT_EQ(moved.size(), cases.size());
  for (std::size_t i = 0; i < moved.size(); ++i)
    EXPECT_TRUE(moved[i].pose.linear().isApprox(cases[i].second, 1e-12)) << i << ":\n" << moved[i].pose.linear();
}

// Found open by the issue-8 review: a window carrying a non-finite goal, cell or obstacle position
// was built and handed to the guidance and the client's FCL world. build() now refuses such a
// window and names the field; the client keeps its last window (buildBundle).
TEST(WireWindow, WindowWithAValueTheGuidanceCannotTakeIsRefusedNamingIt) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const auto set = [](Vec3* v, double x, double y, double z) { v->set_x(x), v->set_y(y), v->set_z(z); };
  const auto window = [&] {
    ChannelUpdate u;
    u.set_epoch(4);
    u.set_window(2);
    u.set_chunks(1);
    set(u.mutable_goal(), 0.9, 0.9, 0);
    for (int k = 0; k < 3; ++k) {
      auto* c = u.add_cells();
      c->set_id(10 + k);
      set(c->mutable_centre(), 0.25 + 0.25 * k, 0.5, 0);
      set(c->mutable_size(), 0.25, 0.25, 0);
      c->set_potential(k == 2 ? inf : 1.0 - 0.5 * k);  // +inf: an unreachable cell, allowed
      c->set_cls(CELL_CHANNEL);
      if (k > 0) c->add_neighbours(10 + k - 1);
    }
    set(u.add_path(), 0.1, 0.1, 0);
    set(u.add_path(), 0.9, 0.9, 0);
    auto* o = u.add_obstacles();
    o->set_index(0);
    set(o->mutable_xyz(), 0.5, 0.5, 0);
    o->set_qw(1);
    return u;
  };
  {
    WindowAssembler a(2, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
    ASSERT_EQ(a.add(window()), WindowAssembler::Result::Complete);
    EXPECT_EQ(a.build().size(), 3u);
  }
  using Edit = std::function<void(ChannelUpdate&)>;
  const std::vector<std::pair<Edit, std::string>> cases{
      {[&](ChannelUpdate& u) { u.mutable_goal()->set_x(nan); }, "goal is not finite"},
      {[&](ChannelUpdate& u) { u.mutable_goal()->set_z(inf); }, "goal is not finite"},
      {[&](ChannelUpdate& u) { u.mutable_cells(1)->mutable_centre()->set_y(-inf); }, "cell 11: centre is not finite"},
      {[&](ChannelUpdate& u) { u.mutable_cells(0)->mutable_size()->set_x(nan); }, "cell 10: size is not finite"},
      {[&](ChannelUpdate& u) { u.mutable_cells(2)->mutable_size()->set_y(0); }, "cell 12: size 0 on axis 1"},
      {[&](ChannelUpdate& u) { u.mutable_cells(2)->mutable_size()->set_z(-1e-9); }, "cell 12: size -1e-09 on axis 2"},
      {[&](ChannelUpdate& u) { u.mutable_cells(0)->set_potential(nan); }, "cell 10: potential nan"},
      {[&](ChannelUpdate& u) { u.mutable_cells(0)->set_potential(-nan); }, "cell 10: potential nan"},
      {[&](ChannelUpdate& u) { u.mutable_cells(1)->set_potential(-inf); }, "cell 11: potential -inf"},
      {[&](ChannelUpdate& u) { u.mutable_path(1)->set_x(inf); }, "chunk 0: a path point is not finite"},
      {[&](ChannelUpdate& u) { u.mutable_obstacles(0)->mutable_xyz()->set_z(nan); },
       "moved obstacle 0: position is not finite"},
      {[&](ChannelUpdate& u) { u.mutable_slice()->set_w(2); }, "slice is not a unit quaternion"},
      {[&](ChannelUpdate& u) { u.mutable_slice()->set_x(nan); }, "slice is not a unit quaternion"},
      {[&](ChannelUpdate& u) { u.mutable_slice(); }, "slice is not a unit quaternion"},  // all zero
      {[&](ChannelUpdate& u) { u.set_heading_cut(3.2); }, "heading_cut is not a heading in [-pi, pi]"},
      {[&](ChannelUpdate& u) { u.set_heading_cut(nan); }, "heading_cut is not a heading in [-pi, pi]"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    ChannelUpdate u = window();
    cases[k].first(u);
    WindowAssembler a(2, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
    ASSERT_EQ(a.add(u), WindowAssembler::Result::Complete) << k;
    try {
      (void)a.build();
      ADD_FAILURE() << "case " << k << " built: " << u.ShortDebugString();
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), cases[k].second) << "case " << k;
    }
  }
}

// SE3: a window names the orientation its cells were planned at, in its first chunk; the client
// builds its contact world at it. A window without one is of a translation-only scene.
TEST(WireWindow, AWindowCarriesItsSliceAndAPoseItsOrientation) {
  const auto slice = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  guidance::CellModel model;
  model.dim = 3;
  model.lo = Eigen::Vector3d::Zero();
  model.hi = Eigen::Vector3d::Ones();
  for (int k = 0; k < 200; ++k) {  // enough cells for several chunks: the slice rides in the first
    Cell c;
    c.centre = Eigen::Vector3d(0.0025 + 0.005 * k, 0.5, 0.5);
    c.size = Eigen::Vector3d(0.005, 0.005, 0.005);
    c.potential = 1.0 - 0.004 * k;
    model.cells.push_back(c);
    if (k > 0) model.adj.push_back(k - 1);
    model.adj_offset.push_back(std::int32_t(model.adj.size()));
  }
  model.goal_cell = 199;
  model.goal = model.cells.back().centre;
  std::vector<std::int32_t> ids(200);
  for (int k = 0; k < 200; ++k) ids[std::size_t(k)] = k;
  for (const bool sliced : {true, false}) {
    WindowInfo info{5, 2, 0, 0, std::nullopt, std::nullopt};
    if (sliced) info.slice = slice;
    if (!sliced) info.heading_cut = -2.356;  // SE2's own: the heading cut, in the first chunk too
    const auto chunks = encodeWindow(model, ids, info);
    ASSERT_GT(chunks.size(), 1u);
    for (std::size_t k = 1; k < chunks.size(); ++k) EXPECT_FALSE(chunks[k].channel().has_slice()) << k;
    for (std::size_t k = 1; k < chunks.size(); ++k) EXPECT_FALSE(chunks[k].channel().has_heading_cut()) << k;
    WindowAssembler a(3, model.lo, model.hi);
    for (auto it = chunks.rbegin(); it != chunks.rend(); ++it) (void)a.add(it->channel());
    ASSERT_TRUE(a.complete());
    (void)a.build();
    ASSERT_EQ(a.slice().has_value(), sliced);
    if (sliced) {
      EXPECT_LT(a.slice()->angularDistance(slice), 1e-12);
    }
    ASSERT_EQ(a.headingCut().has_value(), !sliced);
    if (!sliced) {
      EXPECT_EQ(*a.headingCut(), -2.356);
    }
  }
  // A pose's orientation: a unit quaternion reads as itself, anything else as none.
  Pose p;
  toWire(p.mutable_orientation(), slice);
  ASSERT_TRUE(fromWire(p.orientation()).has_value());
  EXPECT_LT(fromWire(p.orientation())->angularDistance(slice), 1e-12);
  p.mutable_orientation()->set_w(p.orientation().w() * 1.01);
  EXPECT_FALSE(fromWire(p.orientation()).has_value());
  p.mutable_orientation()->set_w(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(fromWire(p.orientation()).has_value());
  EXPECT_FALSE(fromWire(Quaternion{}).has_value());
}
