// The split system over real UDP on loopback: ariadne-server and ariadne-client as processes, and
// a scripted peer (this test) that speaks the protocol to the server to attack it.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "ariadne.pb.h"
#include "ariadne/proto/link.h"
#include "process.h"
#include "test_support.h"

using namespace ariadne;

namespace {
const std::string kBin = ARIADNE_BIN_DIR;
const std::string kScenes = ARIADNE_SCENE_DIR;
const std::string kConfigs = ARIADNE_CONFIG_DIR;

std::string keyFile() {
  static const std::string k = test::writeFile("split.key", std::string(64, 'c') + "\n");
  return k;
}

struct Server {
  std::unique_ptr<test::Process> proc;
  int port = 0;
  explicit Server(const std::string& tag, int fixedPort = 0, const std::string& scene = "maze2d.xml",
                  bool insecure = false) {
    const std::string out = (test::tempDir() / ("server-" + tag + ".log")).string();
    std::vector<std::string> argv{kBin + "/ariadne-server", "--scene", kScenes + "/" + scene, "--listen",
                                  "127.0.0.1:" + std::to_string(fixedPort)};
    if (insecure) argv.push_back("--insecure");
    else argv.insert(argv.end(), {"--key-file", keyFile()});
    proc = std::make_unique<test::Process>(argv, out);
    const std::string line = proc->waitFor("listening on 127.0.0.1:", 20);
    if (!line.empty()) port = std::stoi(line.substr(line.rfind(':') + 1));
  }
};

std::vector<std::string> clientArgs(int port, const std::vector<std::string>& extra, bool insecure = false) {
  std::vector<std::string> argv{kBin + "/ariadne-client", "--server", "127.0.0.1:" + std::to_string(port), "--device",
                                "sim", "--operator", kConfigs + "/operators/careful.yaml"};
  if (insecure) argv.push_back("--insecure");
  else argv.insert(argv.end(), {"--key-file", keyFile()});
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

test::Process client(const std::string& tag, int port, const std::vector<std::string>& extra, bool insecure = false) {
  return test::Process(clientArgs(port, extra, insecure), (test::tempDir() / ("client-" + tag + ".log")).string());
}

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}
}  // namespace

TEST(SplitSystem, MazeCompletedByTheSimulatedOperatorWithoutCollisions) {
  Server s("maze");
  ASSERT_GT(s.port, 0) << s.proc->output();
  const std::string report = (test::tempDir() / "maze-report.json").string();
  auto c = client("maze", s.port, {"--until-goal", "--seconds", "60", "--json", report});
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_EQ(j["collisions"], 0) << j.dump(2);
  EXPECT_GT(j["channel_updates"].get<int>(), 5);
  EXPECT_GT(j["loop"]["ticks"].get<int>(), 1000);
  EXPECT_GT(j["link"]["received"].get<int>(), 100);
  EXPECT_GT(j["link"]["rtt_p50_us"].get<double>(), 0.0);
  EXPECT_EQ(j["watchdog"]["fades"], 0);
  // Prefetch: the loop almost never finds the user outside its cached window.
  EXPECT_LT(j["loop"]["out_of_window_ticks"].get<double>(), 0.01 * j["loop"]["guided_ticks"].get<double>()) << j.dump(2);
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0);
  EXPECT_NE(s.proc->output().find("stopped: sessions 1"), std::string::npos) << s.proc->output();
}

TEST(SplitSystem, SessionsAtOnceEachWithItsOwnMethod) {
  Server s("three");
  ASSERT_GT(s.port, 0) << s.proc->output();
  std::vector<std::string> methods = {"balls", "path", "none"};
  std::vector<std::unique_ptr<test::Process>> clients;
  for (const auto& m : methods) {
    const std::string report = (test::tempDir() / ("three-" + m + ".json")).string();
    clients.push_back(std::make_unique<test::Process>(
        clientArgs(s.port, {"--method", m, "--until-goal", "--seconds", "60", "--json", report}),
        (test::tempDir() / ("client-three-" + m + ".log")).string()));
  }
  for (std::size_t k = 0; k < methods.size(); ++k) {
    ASSERT_EQ(clients[k]->wait(90), 0) << clients[k]->output();
    const auto j = readJson((test::tempDir() / ("three-" + methods[k] + ".json")).string());
    EXPECT_TRUE(j["completed"].get<bool>()) << methods[k] << j.dump(2);
    EXPECT_EQ(j["method"], methods[k]);
    if (methods[k] == "none") EXPECT_EQ(j["peak_force_n"].get<double>(), 0.0);  // no guidance, no force
    else EXPECT_GT(j["peak_force_n"].get<double>(), 0.1) << methods[k];        // guided over the link
  }
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0);
  EXPECT_NE(s.proc->output().find("stopped: sessions 3"), std::string::npos) << s.proc->output();
}

TEST(SplitSystem, GoalChangeMidRunReachesTheClientWhichCompletesThere) {
  // Both sides --insecure here, so that mode runs end to end too.
  Server s("goal", 0, "maze2d.xml", true);
  ASSERT_GT(s.port, 0) << s.proc->output();
  EXPECT_NE(s.proc->output().find("not authenticated"), std::string::npos);
  const std::string report = (test::tempDir() / "goal-report.json").string();
  auto c = client("goal", s.port, {"--until-goal", "--seconds", "60", "--goal-at", "1.5:0.05,0.95", "--json", report},
                  true);
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  // The top-left corner: another branch of the maze than the shipped goal's.
  EXPECT_NEAR(j["goal"][0].get<double>(), 0.05, 1e-9);
  EXPECT_NEAR(j["goal"][1].get<double>(), 0.95, 1e-9);
  EXPECT_LT(std::hypot(j["end"][0].get<double>() - 0.05, j["end"][1].get<double>() - 0.95), 0.011);
  EXPECT_NE(s.proc->output().find("new goal (0.05, 0.95"), std::string::npos) << s.proc->output();
}

TEST(SplitSystem, KilledServerFadesTheForceAndAServerComingBackResumesGuidance) {
  // A port below the ephemeral range (32768+), so that no other test's server can be handed it
  // while this one is down.
  const int fixed = 20000 + int(getpid() % 10000);
  Server a("kill-a", fixed);
  ASSERT_GT(a.port, 0) << a.proc->output();
  const std::string report = (test::tempDir() / "kill-report.json").string();
  auto c = client("kill", a.port,
                  {"--until-goal", "--seconds", "60", "--fade", "0.3", "--link-timeout", "0.1", "--json", report});
  ASSERT_FALSE(c.waitFor("session 1", 10).empty()) << c.output();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  a.proc->signal(SIGKILL);
  a.proc->wait(5);
  ASSERT_FALSE(c.waitFor("link lost", 5).empty()) << c.output();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  Server b("kill-b", fixed);
  ASSERT_EQ(b.port, a.port) << b.proc->output();
  ASSERT_FALSE(c.waitFor("link back", 10).empty()) << c.output();
  ASSERT_EQ(c.wait(90), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_GE(j["watchdog"]["fades"].get<int>(), 1) << j.dump(2);
  EXPECT_EQ(j["watchdog"]["min_gain"].get<double>(), 0.0);             // faded all the way
  EXPECT_LE(j["watchdog"]["longest_fade_s"].get<double>(), 0.3 + 0.01);  // within the configured time
  EXPECT_GE(j["link"]["reconnects"].get<int>(), 1);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
}

TEST(SplitSystem, VersionMismatchIsRefusedWithAClearError) {
  Server s("version");
  ASSERT_GT(s.port, 0) << s.proc->output();
  auto c = client("version", s.port, {"--protocol-version", "99"});
  EXPECT_EQ(c.wait(20), 2) << c.output();
  EXPECT_NE(c.output().find("protocol version 99 is not this server's version 1"), std::string::npos) << c.output();
  EXPECT_FALSE(s.proc->waitFor("refused", 5).empty()) << s.proc->output();
}

TEST(SplitSystem, BothSidesRefuseToStartWithoutAKeyUnlessInsecure) {
  auto r = test::run(kBin + "/ariadne-server --scene " + kScenes + "/maze2d.xml --listen 127.0.0.1:0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--insecure"), std::string::npos) << r.out;
  r = test::run(kBin + "/ariadne-client --server 127.0.0.1:9 --device sim");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--insecure"), std::string::npos) << r.out;
  const std::string bad = test::writeFile("bad.key", "xyz\n");
  r = test::run(kBin + "/ariadne-server --scene " + kScenes + "/maze2d.xml --listen 127.0.0.1:0 --key-file " + bad);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("bad.key:1"), std::string::npos) << r.out;
}

// --- a scripted peer against the real server ---

namespace {
struct Peer {
  int fd = -1;
  sockaddr_in to{};
  explicit Peer(int port) {
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    to.sin_family = AF_INET;
    to.sin_port = htons(std::uint16_t(port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Peer() { close(fd); }
  void send(const std::vector<std::uint8_t>& d) {
    sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }
  // The next datagram within `ms`, or empty.
  std::vector<std::uint8_t> receive(int ms) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, ms) <= 0) return {};
    std::vector<std::uint8_t> d(65536);
    const auto n = recv(fd, d.data(), d.size(), 0);
    d.resize(n > 0 ? std::size_t(n) : 0);
    return d;
  }
  // The next datagram that opens under `link` as an envelope with `body`, within `ms`.
  bool expect(wire::SecureLink& link, wire::Envelope::BodyCase body, wire::Envelope& out, int ms, bool replay = true) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < until) {
      const auto d = receive(50);
      if (!d.empty() && link.unpack(d, out, replay) == wire::FrameStatus::Ok && out.body_case() == body) return true;
    }
    return false;
  }
};
}  // namespace

namespace {
// Opens a session as a client would; the session's link is returned in `link`.
bool openSession(Peer& peer, const wire::Key& psk, wire::SecureLink& link, std::vector<std::uint8_t>* helloOut = nullptr) {
  wire::SecureLink hs;
  hs.setKey(psk);
  const auto nonce = wire::randomNonce();
  wire::Envelope hello;
  hello.mutable_hello()->set_protocol_version(wire::kProtocolVersion);
  hello.mutable_hello()->set_client_nonce(std::string(nonce.begin(), nonce.end()));
  hello.mutable_hello()->mutable_caps()->mutable_workspace_lo()->set_x(-0.08);
  hello.mutable_hello()->mutable_caps()->mutable_workspace_lo()->set_y(-0.06);
  hello.mutable_hello()->mutable_caps()->mutable_workspace_lo()->set_z(-0.035);
  hello.mutable_hello()->mutable_caps()->mutable_workspace_hi()->set_x(0.08);
  hello.mutable_hello()->mutable_caps()->mutable_workspace_hi()->set_y(0.06);
  hello.mutable_hello()->mutable_caps()->mutable_workspace_hi()->set_z(0.035);
  hello.mutable_hello()->mutable_caps()->set_max_force(3.3);
  const auto helloBytes = hs.pack(hello);
  if (helloOut) *helloOut = helloBytes;
  peer.send(helloBytes);
  wire::Envelope w;
  if (!peer.expect(hs, wire::Envelope::kWelcome, w, 5000, false)) return false;
  const std::string sn = w.welcome().server_nonce();
  link.setKey(wire::sessionKey(psk, nonce, std::vector<std::uint8_t>(sn.begin(), sn.end())));
  link.setSession(w.welcome().session_id());
  return true;
}
}  // namespace

TEST(SplitSystem, ObstacleMovedOnRequestGivesANewEpochAndWindow) {
  Server s("obstacle", 0, "corridor2d.xml");
  ASSERT_GT(s.port, 0) << s.proc->output();
  Peer peer(s.port);
  wire::SecureLink link;
  ASSERT_TRUE(openSession(peer, wire::loadKeyFile(keyFile()), link));
  auto pose = [&](std::int64_t t) {
    wire::Envelope e;
    e.mutable_pose()->set_device_time_ns(t);
    e.mutable_pose()->mutable_position()->set_x(0.9);
    e.mutable_pose()->mutable_position()->set_y(0.9);
    e.mutable_pose()->set_cell(-1);
    return link.pack(e);
  };
  // Wait for the session's first plan: the answer to a pose carries the epoch.
  wire::Envelope hb;
  std::uint64_t epoch = 0;
  for (int k = 0; k < 100 && epoch == 0; ++k) {
    peer.send(pose(k + 1));
    if (peer.expect(link, wire::Envelope::kHeartbeat, hb, 50)) epoch = hb.heartbeat().epoch();
  }
  ASSERT_EQ(epoch, 1u);
  wire::Envelope move;
  move.mutable_move_obstacle()->set_obstacle(0);  // the left block, up out of the way
  move.mutable_move_obstacle()->mutable_xyz()->set_x(0.2325);
  move.mutable_move_obstacle()->mutable_xyz()->set_y(0.8);
  move.mutable_move_obstacle()->mutable_rpy();
  peer.send(link.pack(move));
  bool newWindow = false;
  for (int k = 0; k < 200 && !newWindow; ++k) {
    peer.send(pose(1000 + k));
    wire::Envelope e;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(30);
    while (std::chrono::steady_clock::now() < until && !newWindow) {
      const auto d = peer.receive(10);
      if (!d.empty() && link.unpack(d, e) == wire::FrameStatus::Ok) {
        if (e.has_heartbeat()) epoch = std::max(epoch, e.heartbeat().epoch());
        newWindow = e.has_channel() && e.channel().epoch() == 2;
      }
    }
  }
  EXPECT_EQ(epoch, 2u);
  EXPECT_TRUE(newWindow);
  EXPECT_FALSE(s.proc->waitFor("obstacle 0 moves to (0.2325, 0.8", 5).empty()) << s.proc->output();
}

TEST(SplitSystem, ForgedReplayedOversizedAndMalformedDatagramsAreCountedAndIgnored) {
  Server s("attack");
  ASSERT_GT(s.port, 0) << s.proc->output();
  const wire::Key psk = wire::loadKeyFile(keyFile());
  Peer peer(s.port);
  wire::SecureLink link;
  std::vector<std::uint8_t> helloBytes;
  ASSERT_TRUE(openSession(peer, psk, link, &helloBytes));
  auto pose = [&](std::int64_t t) {
    wire::Envelope e;
    e.mutable_pose()->set_device_time_ns(t);
    e.mutable_pose()->mutable_position()->set_x(0.5);
    e.mutable_pose()->mutable_position()->set_y(0.5);
    e.mutable_pose()->set_cell(-1);
    return link.pack(e);
  };
  const auto first = pose(1);
  peer.send(first);
  wire::Envelope hb;
  ASSERT_TRUE(peer.expect(link, wire::Envelope::kHeartbeat, hb, 5000));
  EXPECT_EQ(hb.heartbeat().device_time_ns(), 1);
  // The attacks.
  for (int k = 0; k < 5; ++k) peer.send(first);  // replays
  for (int k = 0; k < 4; ++k) {                  // forgeries: one bit flipped
    auto f = pose(100 + k);
    f[f.size() / 2] ^= 0x10;
    peer.send(f);
  }
  for (int k = 0; k < 3; ++k) peer.send(std::vector<std::uint8_t>(1500, 0xab));  // oversized
  for (int k = 0; k < 2; ++k) {  // malformed: a valid tag over bytes that are no envelope
    std::vector<std::uint8_t> junk(40, 0xff);
    wire::seal(junk, link.key());
    peer.send(junk);
  }
  peer.send(helloBytes);  // a replayed hello opens nothing
  // Still served: a fresh pose is answered, then the counts.
  peer.send(pose(777));
  wire::Envelope answer;
  bool answered = false;
  for (int k = 0; k < 100 && !answered; ++k)
    answered = peer.expect(link, wire::Envelope::kHeartbeat, answer, 100) && answer.heartbeat().device_time_ns() == 777;
  EXPECT_TRUE(answered);
  wire::Envelope ask;
  ask.mutable_stats();
  peer.send(link.pack(ask));
  wire::Envelope stats;
  ASSERT_TRUE(peer.expect(link, wire::Envelope::kStats, stats, 5000));
  EXPECT_EQ(stats.stats().dropped_replayed(), 5u);
  EXPECT_EQ(stats.stats().dropped_forged(), 4u);
  EXPECT_EQ(stats.stats().dropped_oversized(), 3u);
  EXPECT_EQ(stats.stats().dropped_malformed(), 2u);
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0);
  // The server's totals: the session's drops and the replayed hello.
  EXPECT_NE(s.proc->output().find("dropped forged 4 replayed 6 malformed 2 oversized 3"), std::string::npos)
      << s.proc->output();
}
