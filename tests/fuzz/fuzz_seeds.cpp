// Writes the generated seed corpora of fuzz_datagram and fuzz_window from real traffic: every
// message kind packed as a server or client would (insecure and under fuzz_datagram's fixed key),
// and windows that wire::encodeWindow cuts out of maze2d's planned model as the server's
// makeWindow/sendWindow do (server/src/serve/server.cpp). Usage: fuzz_seeds tests/fuzz/corpus
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "ariadne/common/scene.h"
#include "ariadne/planner/model.h"
#include "ariadne/planner/planner.h"
#include "ariadne/planner/roadmap.h"
#include "ariadne/wire/channel_codec.h"
#include "ariadne/wire/convert.h"
#include "ariadne/wire/handshake.h"
#include "ariadne/wire/link.h"

using namespace ariadne;
namespace fs = std::filesystem;

namespace {

wire::Key fixedKey() {  // as fuzz_datagram.cpp
  wire::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = std::uint8_t(i * 7 + 1);
  return k;
}

void write(const fs::path& file, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

// The window of cells ahead of `cur` along the descent with every neighbour (makeWindow).
std::vector<std::int32_t> windowIds(const guidance::CellModel& m, std::int32_t cur, int ahead) {
  std::set<std::int32_t> ids;
  for (std::int32_t c = cur, k = 0; c >= 0 && k <= ahead; c = m.nextCell(c), ++k) {
    ids.insert(c);
    for (std::int32_t j : m.neighbours(c)) ids.insert(j);
    if (c == m.goal_cell) break;
  }
  return {ids.begin(), ids.end()};
}

// fuzz_window's input: each chunk as a 2-byte little-endian length and its ChannelUpdate bytes.
void appendChunks(std::vector<std::uint8_t>& out, const std::vector<wire::Envelope>& chunks,
                  const std::vector<std::size_t>& order) {
  for (std::size_t k : order) {
    const std::string b = chunks[k].channel().SerializeAsString();
    out.push_back(std::uint8_t(b.size() & 0xff));
    out.push_back(std::uint8_t(b.size() >> 8));
    out.insert(out.end(), b.begin(), b.end());
  }
}

std::vector<std::size_t> inOrder(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds CORPUS_DIR (tests/fuzz/corpus)\n");
    return 2;
  }
  const fs::path root = argv[1];
  const fs::path dgram = root / "fuzz_datagram", win = root / "fuzz_window";
  fs::create_directories(dgram);
  fs::create_directories(win);

  const Scene scene = loadScene(ARIADNE_SCENE_DIR "/maze2d.xml");
  planner::KauthamPlanner P(scene, 1);
  if (P.solve() != planner::PlanStatus::Solved) {
    std::fprintf(stderr, "maze2d did not plan\n");
    return 1;
  }
  const guidance::CellModel model = planner::makeCellModel(P);
  const auto path = planner::clearSolutionPath(P.scene(), P.init(), P.goal(), 0.5, 2.0);
  const std::int32_t init = model.locate(scene.init, -1);
  std::vector<std::int32_t> chain;
  for (std::int32_t c = init; c >= 0 && chain.size() < 4096; c = model.nextCell(c)) chain.push_back(c);
  std::printf("maze2d: %zu cells, channel of %zu from the init cell, path of %zu points\n", model.size(), chain.size(),
              path.size());

  // --- windows ---
  wire::MovedObstacle moved;
  moved.index = 3;
  moved.pose.translation() = Eigen::Vector3d(0.42, 0.17, 0);
  moved.pose.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto window = [&](std::int32_t cur, int ahead, std::uint64_t epoch, std::uint64_t no, bool withPath, bool withMoved) {
    const auto ids = windowIds(model, cur, ahead);
    std::vector<wire::MovedObstacle> mv;
    if (withMoved) mv.push_back(moved);
    return wire::encodeWindow(model, ids, wire::WindowInfo{7, epoch, no, cur, std::nullopt, std::nullopt},
                              withPath ? std::span<const Eigen::Vector3d>(path) : std::span<const Eigen::Vector3d>(),
                              mv);
  };
  const std::int32_t mid = chain[chain.size() / 2], nearGoal = chain[chain.size() > 3 ? chain.size() - 3 : 0];
  struct Seed {
    const char* name;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Seed> windows;
  {
    const auto w = window(init, 16, 1, 0, false, false);
    Seed s{"init_in_order", {}};
    appendChunks(s.bytes, w, inOrder(w.size()));
    windows.push_back(s);
    Seed r{"init_reversed_with_duplicate", {}};
    auto order = inOrder(w.size());
    std::reverse(order.begin(), order.end());
    order.insert(order.begin() + 1, order.front());
    appendChunks(r.bytes, w, order);
    windows.push_back(r);
    std::printf("window from the init cell: %zu chunks\n", w.size());
  }
  {
    const auto w = window(mid, 16, 2, 0, true, true);
    Seed s{"mid_path_and_moved_obstacle", {}};
    appendChunks(s.bytes, w, inOrder(w.size()));
    windows.push_back(s);
  }
  {
    const auto w = window(nearGoal, 16, 1, 3, false, false);
    Seed s{"near_goal", {}};
    appendChunks(s.bytes, w, inOrder(w.size()));
    windows.push_back(s);
  }
  {
    const auto w = window(init, 2, 1, 0, false, false);
    Seed s{"small_single_window", {}};
    appendChunks(s.bytes, w, inOrder(w.size()));
    windows.push_back(s);
  }
  {  // window 0 complete, then window 1 of the same epoch, then a stale chunk of window 0
    const auto w0 = window(init, 2, 1, 0, false, false), w1 = window(chain[2], 2, 1, 1, false, false);
    Seed s{"newer_window_then_stale", {}};
    appendChunks(s.bytes, w0, inOrder(w0.size()));
    appendChunks(s.bytes, w1, inOrder(w1.size()));
    appendChunks(s.bytes, w0, {0});
    windows.push_back(s);
  }
  {  // a new epoch interrupts an incomplete window
    const auto w0 = window(init, 16, 1, 0, false, false), w1 = window(mid, 2, 2, 0, false, true);
    Seed s{"new_epoch_interrupts", {}};
    appendChunks(s.bytes, w0, {0});
    appendChunks(s.bytes, w1, inOrder(w1.size()));
    windows.push_back(s);
  }
  for (const auto& s : windows) write(win / (std::string("gen_") + s.name), s.bytes);

  // --- datagrams: the first byte is fuzz_datagram's mode (bit 0 insecure, bit 1 replay checks,
  // bits 2-3 session id) ---
  const wire::Key key = fixedKey();
  auto datagram = [&](const std::string& name, wire::Envelope e, bool handshake) {
    for (bool insecure : {true, false}) {
      wire::SecureLink link;
      link.setKey(insecure ? std::nullopt : std::optional<wire::Key>(key));
      const std::uint64_t session = handshake ? 0 : 1;
      link.setSession(session);
      const auto d = link.pack(e);
      std::vector<std::uint8_t> bytes{std::uint8_t((insecure ? 1 : 0) | (handshake ? 0 : 2) | session << 2)};
      bytes.insert(bytes.end(), d.begin(), d.end());
      write(dgram / ("gen_" + name + (insecure ? "_insecure" : "_keyed")), bytes);
    }
  };
  wire::Nonce nonce;
  nonce.fill(0x5a);
  wire::Envelope hello;  // the client's own: the default HelloParams
  wire::makeHello(wire::HelloParams{}, nonce, hello);
  datagram("hello", hello, true);
  wire::Envelope challenge;  // the server's answer to it, the cookie to bring back
  wire::makeChallenge(hello.hello(), std::string(16, '\x33'), challenge);
  datagram("challenge", challenge, true);
  {
    wire::SceneSummary s;
    s.set_name("maze2d");
    s.set_dim(2);
    wire::toWire(s.mutable_lo(), scene.lo);
    wire::toWire(s.mutable_hi(), scene.hi);
    wire::toWire(s.mutable_init(), scene.init);
    wire::toWire(s.mutable_goal(), scene.goal);
    s.set_workspace_scale(6.25);
    wire::toWire(s.mutable_workspace_offset(), Eigen::Vector3d(0.5, 0.5, 0));
    s.set_force_scale(1);
    s.set_file("configs/scenes/maze2d.xml");
    s.set_sha256(std::string(32, '\x11'));
    s.set_obstacles(std::uint32_t(scene.obstacles.size()));
    wire::Nonce serverNonce;
    serverNonce.fill(0x33);
    wire::Envelope e;
    wire::makeWelcome(hello.hello(), 1, serverNonce, 4000, s, e);
    datagram("welcome", e, true);
  }
  {
    wire::Envelope e;  // without a code, as a peer that sends none
    wire::makeRefused(wire::REFUSAL_UNSPECIFIED, "protocol version 99 is not this server's version 1", e);
    datagram("refused", e, true);
  }
  {
    wire::Envelope e;
    auto* p = e.mutable_pose();
    p->set_device_time_ns(123456789012);
    wire::toWire(p->mutable_position(), scene.init);
    wire::toWire(p->mutable_velocity(), Eigen::Vector3d(0.01, -0.02, 0));
    p->set_cell(init);
    p->set_epoch(1);
    p->set_window(0);
    p->set_has_window(true);
    datagram("pose", e, false);
  }
  {
    wire::Envelope e = window(init, 16, 1, 0, false, true).front();
    e.mutable_channel()->set_echo_device_time_ns(123456789012);
    datagram("channel_update", e, false);
  }
  {
    wire::Envelope e;
    wire::toWire(e.mutable_set_goal()->mutable_goal(), Eigen::Vector3d(0.05, 0.95, 0));
    datagram("set_goal", e, false);
  }
  {
    wire::Envelope e;
    auto* m = e.mutable_move_obstacle();
    m->set_obstacle(3);
    wire::toWire(m->mutable_xyz(), Eigen::Vector3d(0.42, 0.17, 0));
    wire::toWire(m->mutable_rpy(), Eigen::Vector3d(0, 0, 0.3));
    datagram("move_obstacle", e, false);
  }
  {
    wire::Envelope e;
    e.mutable_set_method()->set_method(wire::METHOD_PATH);
    datagram("set_method", e, false);
  }
  {
    wire::Envelope e;
    e.mutable_heartbeat()->set_device_time_ns(123456789012);
    e.mutable_heartbeat()->set_epoch(2);
    datagram("heartbeat", e, false);
  }
  {
    wire::Envelope e;
    auto* s = e.mutable_stats();
    s->set_poses_received(2500), s->set_updates_sent(40), s->set_dropped_forged(1), s->set_dropped_replayed(2);
    s->set_dropped_malformed(3), s->set_dropped_oversized(4), s->set_windows_sent(12), s->set_epoch(2);
    datagram("session_stats", e, false);
  }
  {
    wire::Envelope e;
    e.mutable_bye();
    datagram("bye", e, false);
  }
  std::printf("wrote %zu window seeds to %s and datagram seeds to %s\n", windows.size(), win.c_str(), dgram.c_str());
  return 0;
}
