// Sessions that strangers cannot disturb: real servers on loopback, attacked by scripted peers
// (crafted, captured and replayed datagrams) and by a scripted server the real client talks to.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <thread>

#include "split_support.h"

using namespace ariadne;
using namespace ariadne::test;

namespace {

// The server process's resident set, in kB (/proc/PID/status VmRSS).
long rssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

// A scripted client over a transport of its own (its own UDP port or DDS key).
struct Scripted {
  std::unique_ptr<wire::ClientTransport> t;
  wire::HelloAttempt attempt;
  wire::SecureLink link;
  std::vector<std::uint8_t> last_copy;  // the last Hello copy sent, for replays
  Scripted(const Server& s, const std::optional<wire::Key>& psk) : t(s.peer()), attempt(scriptedHello(), psk) {
    t->ready(5000);
  }
  std::vector<std::uint8_t> receive(double ms) {
    if (!t->wait(ms)) return {};
    std::vector<std::uint8_t> d(65536);
    d.resize(t->receive(d));
    return d;
  }
  // A new attempt until its Welcome or a refusal, or `seconds`.
  wire::Answer run(double seconds) {
    const wire::Answer last = wire::runAttempt(*t, attempt, seconds, &last_copy);
    if (last.kind == wire::Answer::Kind::Welcome) {
      link.setKey(last.session_key);
      link.setSession(last.session);
    }
    return last;
  }
  // A pose on the session; true when its answer came within `ms`.
  bool alive(std::int64_t stamp, int ms = 2000) {
    wire::Envelope e;
    e.mutable_pose()->set_device_time_ns(stamp);
    e.mutable_pose()->mutable_position()->set_x(0.5);
    e.mutable_pose()->mutable_position()->set_y(0.5);
    e.mutable_pose()->set_cell(-1);
    t->send(wire::Stream::Pose, link.pack(e));
    const std::int64_t until = nowNs() + std::int64_t(ms) * 1'000'000;
    while (nowNs() < until) {
      const auto d = receive(10);
      wire::Envelope a;
      if (!d.empty() && link.unpack(d, a) == wire::FrameStatus::Ok && a.has_heartbeat() &&
          a.heartbeat().device_time_ns() == stamp)
        return true;
    }
    return false;
  }
};

std::string settings(const std::string& text) { return writeFile(testName() + ".yaml", text); }

std::string stopLine(Server& s) {
  s.proc->signal(SIGTERM);
  EXPECT_EQ(s.proc->wait(10), 0) << s.proc->output();
  const std::string out = s.proc->output();
  const auto at = out.find("stopped: ");
  return at == std::string::npos ? out : out.substr(at, out.find('\n', at) - at);
}

}  // namespace

// 200,000 datagrams under no key from 100,000 source ports (four loopback addresses) cost the
// server no memory, and a client with the key connects within a second while they come.
TEST(Security, FloodFromManySourcesCostsNoMemoryAndKeepsNoClientOut) {
  Server s("udp", "flood", 0, "maze2d.xml", false, {"--config", settings("session_timeout_s: 60\n")});
  ASSERT_TRUE(s.up) << s.proc->output();
  const wire::Key psk = wire::loadKeyFile(keyFile());
  Scripted first(s, psk);  // the plan is made and kept: the client below joins it
  ASSERT_EQ(first.run(5).kind, wire::Answer::Kind::Welcome);
  ASSERT_TRUE(first.alive(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long before = rssKb(s.proc->pid());
  ASSERT_GT(before, 0);

  // What the flood sends: a Hello's bytes with a tag under another key.
  wire::Envelope e;
  wire::makeHello(scriptedHello(), wire::randomNonce(), e);
  wire::SecureLink other;
  other.setKey(wire::Key{1, 2, 3});
  const std::vector<std::uint8_t> junk = other.pack(e);
  std::atomic<long> sent{0}, sources{0};
  std::atomic<bool> done{false};
  std::thread flood([&] {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(std::uint16_t(s.port));
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    for (int a = 2; a <= 5 && sources < 100000; ++a)
      for (int port = 20000; port < 46000 && sources < 100000; ++port) {
        const int fd = socket(AF_INET, SOCK_DGRAM, 0);
        sockaddr_in from{};
        from.sin_family = AF_INET;
        from.sin_port = htons(std::uint16_t(port));
        from.sin_addr.s_addr = htonl(0x7f000000u | std::uint32_t(a));
        if (bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof from) == 0) {
          for (int k = 0; k < 2; ++k)
            if (sendto(fd, junk.data(), junk.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to) > 0) ++sent;
          ++sources;
        }
        close(fd);
        if (sources % 2000 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // let it drain
      }
    done = true;
  });
  while (sent < 20000 && !done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  Scripted second(s, psk);
  const std::int64_t t0 = nowNs();
  const wire::Answer a = second.run(5);
  const double took = double(nowNs() - t0) * 1e-9;
  const bool during = !done;
  flood.join();
  EXPECT_EQ(a.kind, wire::Answer::Kind::Welcome);
  EXPECT_LT(took, 1.0) << "connected after " << took << " s";
  EXPECT_TRUE(during) << "the flood ended before the client connected: the test proves nothing";
  EXPECT_EQ(sources.load(), 100000);
  EXPECT_GE(sent.load(), 200000);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const long after = rssKb(s.proc->pid());
  EXPECT_LT(after - before, 2048) << "RSS " << before << " kB before the flood, " << after << " kB after";
  EXPECT_TRUE(second.alive(2));
  const std::string line = stopLine(s);
  EXPECT_NE(line.find("sessions 2,"), std::string::npos) << line;
  std::printf("flood: %ld datagrams from %ld sources; connected in %.3f s; RSS %ld → %ld kB\n", sent.load(),
              sources.load(), took, before, after);
}

// A Hello captured from one server run, with its cookie, opens nothing on the next run, from its
// own address or 72 others; the real client then still finds every slot free.
TEST(Security, HelloCapturedOnOneRunOpensNothingOnTheNext) {
  const wire::Key psk = wire::loadKeyFile(keyFile());
  std::vector<std::uint8_t> captured;
  int port = 0;
  {
    Server s("udp", "capture-1");
    ASSERT_TRUE(s.up) << s.proc->output();
    port = s.port;
    Scripted c(s, psk);
    ASSERT_EQ(c.run(5).kind, wire::Answer::Kind::Welcome);
    captured = c.last_copy;  // the copy that opened it, cookie and all
    stopLine(s);
  }
  Server s("udp", "capture-2", port, "maze2d.xml", false, {"--max-sessions", "64"});
  ASSERT_TRUE(s.up) << s.proc->output();
  std::vector<std::unique_ptr<wire::ClientTransport>> others;
  for (int k = 0; k < 72; ++k) {
    others.push_back(s.peer());
    for (int r = 0; r < 3; ++r) others.back()->send(wire::Stream::Control, captured);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto c = client(s, "after", {"--seconds", "1"});
  EXPECT_EQ(c.wait(30), 0) << c.output();
  const std::string line = stopLine(s);
  EXPECT_NE(line.find("sessions 1,"), std::string::npos) << line << "\n" << s.proc->output();
}

// At a live session: a copy of its Hello gets the same Welcome; a replayed Hello of an earlier
// attempt and a Hello of an older attempt arriving late (reordered) open nothing; the session
// stays, answering poses. Only a newer attempt replaces it.
TEST(Security, OldReplayedAndReorderedHellosLeaveALiveSessionOpen) {
  Server s("udp", "stale");
  ASSERT_TRUE(s.up) << s.proc->output();
  const wire::Key psk = wire::loadKeyFile(keyFile());
  Scripted c(s, psk);
  // An attempt that got its Challenge, then waited: its next copy is an older attempt's.
  wire::HelloAttempt older(scriptedHello(), psk);
  older.begin(nowNs());
  c.t->send(wire::Stream::Control, older.copy(nowNs()));
  bool challenged = false;
  for (int k = 0; k < 100 && !challenged; ++k) {
    const auto d = c.receive(20);
    challenged = !d.empty() && older.take(d, nowNs()).kind == wire::Answer::Kind::Challenge;
  }
  ASSERT_TRUE(challenged);
  const auto reordered = older.copy(nowNs());
  // The first session, then a newer attempt that replaces it (a client restarted on its port).
  ASSERT_EQ(c.run(5).kind, wire::Answer::Kind::Welcome);
  const auto firstHello = c.last_copy;
  const std::uint64_t first = c.link.session();
  ASSERT_EQ(c.run(5).kind, wire::Answer::Kind::Welcome);
  const std::uint64_t second = c.link.session();
  ASSERT_NE(first, second);
  ASSERT_TRUE(c.alive(1));
  c.t->send(wire::Stream::Control, c.last_copy);  // a copy: the Welcome again, nothing new
  bool again = false;
  for (int k = 0; k < 100 && !again; ++k) {
    const auto d = c.receive(20);
    if (d.empty()) continue;
    const auto a = wire::acceptAnswer(d, psk, wire::kProtocolVersion, c.attempt.nonce());
    again = a.kind == wire::Answer::Kind::Welcome && a.session == second;
  }
  EXPECT_TRUE(again);
  c.t->send(wire::Stream::Control, firstHello);  // the replaced attempt's Hello, replayed
  c.t->send(wire::Stream::Control, reordered);   // an older attempt's, late
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_TRUE(c.alive(2));
  EXPECT_EQ(c.link.session(), second);
  const std::string line = stopLine(s);
  EXPECT_NE(line.find("sessions 2,"), std::string::npos) << line;
  EXPECT_NE(line.find("replayed 2 "), std::string::npos) << line;
  EXPECT_EQ(s.proc->output().find("closed: silent"), std::string::npos) << s.proc->output();
}

// A server stopped for 2 s (SIGSTOP) keeps its session: the queue of the client's Hellos names
// the live session, and the stall does not count as the client's silence.
TEST(Security, ServerStallOfTwoSecondsKeepsTheSession) {
  Server s("udp", "stall");
  ASSERT_TRUE(s.up) << s.proc->output();
  const std::string report = reportPath("stall");
  auto c = client(s, "stall", {"--seconds", "6", "--json", report});
  ASSERT_FALSE(c.waitFor("session 1 with", 20).empty()) << c.output();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  s.proc->signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  s.proc->signal(SIGCONT);
  ASSERT_EQ(c.wait(30), 0) << c.output();
  const auto j = readJson(report);
  EXPECT_EQ(j["link"]["reconnects"], 0) << j.dump(2);
  const std::string line = stopLine(s);
  EXPECT_NE(line.find("sessions 1,"), std::string::npos) << line << "\n" << s.proc->output();
}

// A killed client's session is closed within the 2 s timeout, and its slot is free again.
TEST(Security, KilledClientIsNoticedWithinTwoSeconds) {
  Server s("udp", "killed", 0, "maze2d.xml", false, {"--max-sessions", "1"});
  ASSERT_TRUE(s.up) << s.proc->output();
  auto c = client(s, "killed", {"--seconds", "30"});
  ASSERT_FALSE(c.waitFor("session 1 with", 20).empty()) << c.output();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  c.signal(SIGKILL);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(s.proc->waitFor("session 1 closed: silent", 5).empty()) << s.proc->output();
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(took, 2.6);
  auto next = client(s, "next", {"--seconds", "1"});
  EXPECT_EQ(next.wait(30), 0) << next.output();
}

// Sessions from one address beyond max_sessions_per_source are refused with the reason.
TEST(Security, SessionsPerSourceAreLimited) {
  Server s("udp", "per-source", 0, "maze2d.xml", false, {"--config", settings("max_sessions_per_source: 2\n")});
  ASSERT_TRUE(s.up) << s.proc->output();
  const wire::Key psk = wire::loadKeyFile(keyFile());
  Scripted a(s, psk), b(s, psk), c(s, psk);
  EXPECT_EQ(a.run(5).kind, wire::Answer::Kind::Welcome);
  EXPECT_EQ(b.run(5).kind, wire::Answer::Kind::Welcome);
  const wire::Answer r = c.run(5);
  EXPECT_EQ(r.kind, wire::Answer::Kind::Refused);
  EXPECT_EQ(r.code, wire::REFUSAL_LIMIT);
  EXPECT_NE(r.reason.find("max_sessions_per_source"), std::string::npos) << r.reason;
}

// A goal inside a wall is refused to its sender and logged; the plan it shared stays solved for
// the next session, which gets its channel.
TEST(Security, GoalInsideAWallIsRefusedAndLeavesThePlanAsItWas) {
  Server s("udp", "poison");
  ASSERT_TRUE(s.up) << s.proc->output();
  auto bad = client(s, "bad", {"--seconds", "2", "--goal-at", "0.2:0.1,0.2"});
  EXPECT_EQ(bad.wait(30), 0) << bad.output();
  EXPECT_NE(bad.output().find("goal refused: goal inside an obstacle"), std::string::npos) << bad.output();
  EXPECT_NE(s.proc->output().find("goal refused"), std::string::npos) << s.proc->output();
  const std::string report = reportPath("after");
  auto next = client(s, "after", {"--until-goal", "--seconds", "60", "--json", report});
  EXPECT_EQ(next.wait(90), 0) << next.output();
  const auto j = readJson(report);
  EXPECT_TRUE(j["completed"].get<bool>()) << j.dump(2);
  EXPECT_GT(j["channel_updates"].get<int>(), 0);
}

// Long links: every copy of an attempt carries its nonce, so a Welcome to any of them opens the
// session, at round trips far above the first retransmission timeout. The connect time is
// printed; several impairment seeds, each a different pattern of loss.
namespace {
double connectSeconds(const Server& s, const std::string& tag, const std::vector<std::string>& impairment) {
  std::vector<std::string> extra{"--seconds", "1", "--handshake-timeout", "15"};
  extra.insert(extra.end(), impairment.begin(), impairment.end());
  const auto t0 = std::chrono::steady_clock::now();
  auto c = client(s, tag, extra);
  const bool opened = !c.waitFor("session ", 20).empty();
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(c.wait(40), 0) << c.output();
  EXPECT_TRUE(opened) << c.output();
  return opened ? took : 1e9;
}
}  // namespace

TEST(LongLink, ThreeHundredMillisecondRoundTripConnectsAtOnce) {
  Server s("udp", "rtt300");
  ASSERT_TRUE(s.up) << s.proc->output();
  const double t = connectSeconds(s, "rtt300", {"--delay-ms", "150"});
  std::printf("300 ms round trip: connected in %.2f s\n", t);
  EXPECT_LT(t, 2.5);
}

TEST(LongLink, OneSecondEachWayAndThirtyPercentLossConnectsWithinTenSeconds) {
  Server s("udp", "rtt2000");
  ASSERT_TRUE(s.up) << s.proc->output();
  for (const char* seed : {"1", "2", "3"}) {
    const double t =
        connectSeconds(s, std::string("rtt2000-") + seed,
                       {"--delay-ms", "1000", "--jitter-ms", "200", "--loss", "0.3", "--impair-seed", seed});
    std::printf("2 s round trip, 30 %% loss, seed %s: connected in %.2f s\n", seed, t);
    EXPECT_LT(t, 10.0) << "seed " << seed;
  }
}

// A scripted server (a plain UDP socket) answers the real client's first Hello "busy": the
// client asks again, the same attempt, after about half a second, instead of exiting; a "full"
// then ends it with exit 2 and the reason.
TEST(Security, BusyServerIsAskedAgainNotGivenUp) {
  const std::string key = keyFile();
  const wire::Key psk = wire::loadKeyFile(key);
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in at{};
  at.sin_family = AF_INET;
  at.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&at), sizeof at), 0);
  socklen_t len = sizeof at;
  getsockname(fd, reinterpret_cast<sockaddr*>(&at), &len);
  const std::string port = std::to_string(ntohs(at.sin_port));
  timeval tv{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  Process c({kBin + "/ariadne-client", "--device", "sim", "--server", "127.0.0.1:" + port, "--key-file", key},
            (tempDir() / "client-busy.log").string());
  wire::SecureLink hs;
  hs.setKey(psk);
  // The next Hello the client sends: its nonce, and when it came.
  auto nextHello = [&](sockaddr_in& from, std::string& nonce) {
    std::vector<std::uint8_t> d(2048);
    socklen_t fl = sizeof from;
    const ssize_t n = recvfrom(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&from), &fl);
    if (n <= 0) return false;
    d.resize(std::size_t(n));
    wire::Envelope e;
    if (hs.unpack(d, e, false) != wire::FrameStatus::Ok || !e.has_hello()) return false;
    nonce = e.hello().client_nonce();
    return true;
  };
  auto answer = [&](const sockaddr_in& to, wire::RefusalCode code, const std::string& why) {
    wire::Envelope r;
    wire::makeRefused(code, why, r);
    const auto d = hs.pack(r);
    sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  };
  sockaddr_in from{};
  std::string first, again;
  ASSERT_TRUE(nextHello(from, first)) << c.output();
  answer(from, wire::REFUSAL_BUSY, "server busy, try again");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(nextHello(from, again)) << c.output();
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(again, first);  // the same attempt
  EXPECT_GT(waited, 0.4);
  answer(from, wire::REFUSAL_FULL, "server full (1 sessions)");
  EXPECT_EQ(c.wait(10), 2) << c.output();
  EXPECT_NE(c.output().find("asking again"), std::string::npos) << c.output();
  EXPECT_NE(c.output().find("server full"), std::string::npos) << c.output();
  close(fd);
}
