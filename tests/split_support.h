#pragma once
#include <chrono>
// What the process tests of the split system share: the server as a process on UDP or DDS (DDS
// confined to loopback, a domain per test process), a key per test, the client's command line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ariadne/wire/ariadne.pb.h"
#include "ariadne/wire/dds_transport.h"
#include "ariadne/wire/handshake.h"
#include "ariadne/wire/link.h"
#include "ariadne/wire/udp_transport.h"
#include "process.h"
#include "test_support.h"

namespace ariadne::test {
inline const std::string kBin = ARIADNE_BIN_DIR;
inline const std::string kScenes = ARIADNE_SCENE_DIR;
inline const std::string kConfigs = ARIADNE_CONFIG_DIR;

// Children inherit the environment: DDS stays on loopback for them and for this process.
inline const bool kLoopbackDds = [] {
  setenv("CYCLONEDDS_URI", ("file://" + kConfigs + "/dds/loopback.xml").c_str(), 1);
  return true;
}();
inline const int kDomain = 1 + int(getpid() % 200);

inline std::string testName() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string n = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

inline std::string keyFile() {
  // A key of its own per test: a datagram from another test's peer fails the tag.
  std::string hex;
  std::size_t h = std::hash<std::string>{}(testName());
  for (int k = 0; k < 64; ++k) hex += "0123456789abcdef"[((h >> (4 * (k % 16))) & 15) ^ std::size_t(k / 16)];
  // Written beside and renamed into place: a client started a moment ago may be reading it, and
  // must never see it truncated (three clients started in a row did, and refused the key).
  const std::string tmp = writeFile(testName() + ".key.tmp", hex + "\n");
  const std::string path = (tempDir() / (testName() + ".key")).string();
  std::filesystem::rename(tmp, path);
  return path;
}

inline std::string sceneName(const std::string& file) {
  const std::string base = file.substr(file.rfind('/') + 1);  // npos + 1: the whole name
  return base.substr(0, base.rfind('.'));
}

struct Server {
  std::string transport, scene;
  std::unique_ptr<Process> proc;
  int port = 0;
  bool up = false;
  Server(const std::string& transport_, const std::string& tag, int fixedPort = 0,
         const std::string& sceneFile = "maze2d.xml", bool insecure = false, const std::vector<std::string>& extra = {})
      : transport(transport_), scene(sceneName(sceneFile)) {
    const std::string out = (tempDir() / ("server-" + transport + "-" + tag + ".log")).string();
    // A shipped scene by name, or any scene file by its absolute path.
    const std::string path = !sceneFile.empty() && sceneFile[0] == '/' ? sceneFile : kScenes + "/" + sceneFile;
    std::vector<std::string> argv{kBin + "/ariadne-server", "--scene", path, "--transport", transport};
    if (transport == "udp") argv.insert(argv.end(), {"--listen", "127.0.0.1:" + std::to_string(fixedPort)});
    else argv.insert(argv.end(), {"--dds-domain", std::to_string(kDomain)});
    if (insecure) argv.push_back("--insecure");
    else argv.insert(argv.end(), {"--key-file", keyFile()});
    argv.insert(argv.end(), extra.begin(), extra.end());
    proc = std::make_unique<Process>(argv, out);
    if (transport == "udp") {
      const std::string line = proc->waitFor("listening on 127.0.0.1:", 20);
      if (!line.empty()) port = std::stoi(line.substr(line.rfind(':') + 1));
      up = port > 0;
    } else {
      up = !proc->waitFor("serving " + scene + " on dds domain", 20).empty();
    }
  }
  // Where a client finds this server.
  std::vector<std::string> address() const {
    if (transport == "udp") return {"--server", "127.0.0.1:" + std::to_string(port)};
    return {"--transport", "dds", "--scene-name", scene, "--dds-domain", std::to_string(kDomain)};
  }
  std::unique_ptr<wire::ClientTransport> peer() const {
    if (transport == "udp") return wire::makeUdpClient("127.0.0.1", std::uint16_t(port));
    wire::DdsSettings d;
    d.domain = kDomain;
    return wire::makeDdsClient(scene, d);
  }
};

inline std::vector<std::string> clientArgs(const Server& s, const std::vector<std::string>& extra,
                                           bool insecure = false) {
  std::vector<std::string> argv{kBin + "/ariadne-client", "--device", "sim", "--operator",
                                kConfigs + "/operators/careful.yaml"};
  const auto a = s.address();
  argv.insert(argv.end(), a.begin(), a.end());
  if (insecure) argv.push_back("--insecure");
  else argv.insert(argv.end(), {"--key-file", keyFile()});
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

inline Process client(const Server& s, const std::string& tag, const std::vector<std::string>& extra,
                      bool insecure = false) {
  return Process(clientArgs(s, extra, insecure), (tempDir() / ("client-" + s.transport + "-" + tag + ".log")).string());
}

// A Hello as a client sends it (the simulated Omni's workspace and force), for scripted peers;
// the method, name and gain limits stay unset, as these peers have always sent it.
inline std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

inline wire::HelloParams scriptedHello() {
  wire::HelloParams p;
  p.method = wire::METHOD_NONE;
  p.client_name.clear();
  p.caps.max_stiffness = p.caps.max_damping = p.caps.max_force_rate = 0;
  return p;
}

inline std::string reportPath(const std::string& tag) {
  return (tempDir() / (testName() + "-" + tag + ".json")).string();
}

// The longest a client's loop went between two ticks (a period and its worst lateness, from the
// report): a fade that the clock drives ends on the first tick after its time, so this is the
// most by which a measured fade may exceed the configured one.
inline double longestTickGapS(const nlohmann::json& report) {
  return 1e-3 + report.at("loop").at("lateness_max_us").get<double>() * 1e-6;
}

inline nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace ariadne::test
