// Pose → answer round trip through the real planning server on loopback, beside a bare UDP
// ping-pong between two threads of this process (the floor), interleaved in blocks so both see
// the same machine. Prints p50 / p99 / max of each and the ratio of the p50s (target <= 1.5).
// --rate R paces every round trip at R per second, as the client sends poses (250): both sides
// then wake from idle, which on a VM costs more than the work; 0 runs them back to back.
// --transport dds times the same round trip over Cyclone DDS (server in this process on its own
// domain); its floor is ddsperf ping/pong, which scripts/bench_dds.sh runs beside it.
// Usage: bench_link [SCENE.xml] [--round-trips N] [--rate R] [--transport udp|dds] [--dds-domain D]
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "ariadne/common/tool.h"
#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/haptic/loop.h"
#include "ariadne/wire/handshake.h"
#include "ariadne/wire/link.h"
#include "ariadne/wire/transport.h"
#include "ariadne/server/server.h"
#include "loopback_socket.h"

using namespace ariadne;

namespace {

std::int64_t now() { return haptic::MonotonicClock{}.now(); }

using bench::loopbackUdpSocket;

// Waits for one datagram (ppoll, as the client's network thread does) up to 100 ms.
long waitReceive(int fd, std::uint8_t* buf, std::size_t cap) {
  pollfd p{fd, POLLIN, 0};
  timespec ts{0, 100000000};
  if (ppoll(&p, 1, &ts, nullptr) <= 0) return -1;
  return recv(fd, buf, cap, 0);
}

struct Stats {
  std::vector<double> us;
  double pct(double p) {
    if (us.empty()) return 0;
    std::sort(us.begin(), us.end());
    return us[std::min(us.size() - 1, std::size_t(p * double(us.size())))];
  }
};

// The handshake as every peer makes it (wire/handshake.h), unnamed as the bench always said Hello.
bool handshake(wire::ClientTransport& t, const std::optional<wire::Key>& key, wire::SecureLink& link) {
  wire::HelloParams hp;
  hp.client_name.clear();
  wire::HelloAttempt attempt(hp, key);
  const wire::Answer welcome = wire::runAttempt(t, attempt, 5.0);
  if (welcome.kind != wire::Answer::Kind::Welcome) return false;
  link.setKey(welcome.session_key);
  link.setSession(welcome.session);
  return true;
}

// One pose at q, timed until its heartbeat comes back; -1 when none did (lost or too late).
double poseRoundTrip(wire::ClientTransport& t, wire::SecureLink& link, const Eigen::Vector3d& q) {
  wire::Envelope e;
  const std::int64_t t0 = now();
  auto* p = e.mutable_pose();
  p->set_device_time_ns(t0);
  p->mutable_position()->set_x(q.x());
  p->mutable_position()->set_y(q.y());
  p->mutable_position()->set_z(q.z());
  p->set_cell(-1);
  p->set_has_window(true);  // do not ask for windows: time the answer alone
  p->set_epoch(1);
  t.send(wire::Stream::Pose, link.pack(e));
  std::uint8_t buf[65536];
  for (int tries = 0; tries < 64; ++tries) {
    if (!t.wait(100)) break;
    const std::size_t n = t.receive(buf);
    if (n == 0) break;
    wire::Envelope r;
    if (link.unpack({buf, n}, r) == wire::FrameStatus::Ok && r.has_heartbeat() && r.heartbeat().device_time_ns() == t0)
      return double(now() - t0) / 1e3;
  }
  return -1;
}

void print(Stats& bare, Stats& ariadneRtt, const std::string& transport, bool dds) {
  const double b50 = bare.pct(0.5), a50 = ariadneRtt.pct(0.5);
  if (!dds)
    std::printf("bare UDP ping-pong (64 B)   : n %zu, p50 %.1f us, p99 %.1f us, max %.1f us\n", bare.us.size(), b50,
                bare.pct(0.99), bare.us.empty() ? 0 : bare.us.back());
  std::printf("pose -> answer over %s (server, HMAC): n %zu, p50 %.1f us, p99 %.1f us, max %.1f us\n",
              transport.c_str(), ariadneRtt.us.size(), a50, ariadneRtt.pct(0.99),
              ariadneRtt.us.empty() ? 0 : ariadneRtt.us.back());
  if (!dds) {
    std::printf("p50 ratio: %.2f (target <= 1.5)\n", b50 > 0 ? a50 / b50 : 0.0);
    std::printf(
        "{\"bare_p50_us\": %.1f, \"bare_p99_us\": %.1f, \"pose_p50_us\": %.1f, \"pose_p99_us\": %.1f, \"ratio_p50\": %.3f}\n",
        b50, bare.pct(0.99), a50, ariadneRtt.pct(0.99), b50 > 0 ? a50 / b50 : 0.0);
  } else {  // the floor is ddsperf's, measured by scripts/bench_dds.sh
    std::printf("{\"pose_p50_us\": %.1f, \"pose_p99_us\": %.1f}\n", a50, ariadneRtt.pct(0.99));
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenePath = ARIADNE_SCENE_DIR "/maze2d.xml";
  int roundTrips = 4000;
  double rate = 0;
  std::string transport = "udp";
  int domain = 0;
  CLI::App app{"The split system's pose round trip beside a bare UDP echo, in the same run"};
  ariadne::addVersion(app, "bench_link");
  app.add_option("scene", scenePath, "scene XML file")->capture_default_str();
  app.add_option("--round-trips", roundTrips, "round trips to time")
      ->check(CLI::Range(100, 10000000))
      ->capture_default_str();
  app.add_option("--rate", rate, "poses per second (0: back to back)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--transport", transport, "udp or dds")->check(CLI::IsMember({"udp", "dds"}))->capture_default_str();
  app.add_option("--dds-domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  // The floor: an echo thread on a blocking socket.
  sockaddr_in echoAddr{};
  const int echoFd = loopbackUdpSocket(&echoAddr);
  std::atomic<bool> stop{false};
  std::thread echo([&] {
    std::uint8_t buf[2048];
    while (!stop) {
      sockaddr_in from{};
      socklen_t fl = sizeof from;
      pollfd p{echoFd, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      const auto n = recvfrom(echoFd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &fl);
      if (n > 0) sendto(echoFd, buf, std::size_t(n), 0, reinterpret_cast<sockaddr*>(&from), fl);
    }
  });
  // The server, authenticated as in production.
  server::ServerConfig cfg;
  cfg.key = wire::Key{};
  cfg.key->fill(0x5a);
  cfg.transport.kind = wire::transportKindOf(transport);
  cfg.transport.dds_domain = domain;
  const bool dds = transport == "dds";
  const Scene scene = loadScene(scenePath);
  server::PlanningServer srv(scene, scenePath, cfg);
  std::thread serving([&] { srv.run(stop); });
  const auto link_t = wire::makeClientTransport({cfg.transport.kind, "127.0.0.1", srv.port(), scene.name, domain});
  link_t->ready(5000);
  const int fd = loopbackUdpSocket(nullptr);  // the bare ping-pong's side
  std::uint8_t buf[2048];
  wire::SecureLink link;
  if (!handshake(*link_t, cfg.key, link)) {
    std::fprintf(stderr, "bench_link: no welcome from the server\n");
    stop = true;
    serving.join();
    echo.join();
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the session's plan

  Stats bare, ariadneRtt;
  std::vector<std::uint8_t> ping(64, 0x42);
  const int block = 250;
  std::int64_t slot = now();
  auto pace = [&] {
    if (rate <= 0) return;
    slot += std::int64_t(1e9 / rate);
    haptic::MonotonicClock{}.sleepUntil(slot);
  };
  for (int done = 0; done < roundTrips; done += block) {
    for (int k = 0; k < block && !dds; ++k) {  // bare ping-pong, 64 bytes (UDP only)
      pace();
      const std::int64_t t0 = now();
      sendto(fd, ping.data(), ping.size(), 0, reinterpret_cast<sockaddr*>(&echoAddr), sizeof echoAddr);
      if (waitReceive(fd, buf, sizeof buf) > 0) bare.us.push_back(double(now() - t0) / 1e3);
    }
    for (int k = 0; k < block; ++k) {  // a pose in the start room, answered by a heartbeat
      pace();
      const double us = poseRoundTrip(*link_t, link, scene.init);
      if (us >= 0) ariadneRtt.us.push_back(us);
    }
  }
  stop = true;
  serving.join();
  echo.join();
  print(bare, ariadneRtt, transport, dds);
  close(fd);
  close(echoFd);
  return 0;
}
