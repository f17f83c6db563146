// ariadne-server --scene S.xml [--transport udp|dds] [--listen HOST:PORT] [--dds-domain N]
//                [--key-file K | --insecure] [--config C.yaml] [--view HOST:PORT [--view-token T]]
// The planning server (docs/protocol.md, docs/transports.md). Over UDP port 0 picks a free port
// and the first line on stdout says which; over DDS clients find it by the scene's name. Exits
// cleanly on SIGINT/SIGTERM with a summary line. Exit 2: bad input.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>

#include "ariadne/common/tool.h"
#include "ariadne/kautham/problem.h"
#include "ariadne/wire/version.h"
#include "ariadne/common/error.h"
#include "ariadne/common/address.h"
#include "ariadne/server/server.h"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Ariadne planning server: plans the scene and serves haptic clients over UDP."};
  ariadne::addVersion(app, "ariadne-server", " (protocol " + std::to_string(ariadne::wire::kProtocolVersion) + ")");
  std::string scenePath, listen = "127.0.0.1:7700", keyFile, configFile, level = "info";
  bool insecure = false;
  std::string transport = "udp";
  int domain = 0;
  std::vector<std::string> models;
  app.add_option("--scene", scenePath, "scene XML file, or a Kautham problem (<Problem>)")->required();
  app.add_option("--models", models, ariadne::kautham::kModelsHelp);
  app.add_option("--transport", transport, "udp or dds")->check(CLI::IsMember({"udp", "dds"}))->capture_default_str();
  app.add_option("--dds-domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--listen", listen, "HOST:PORT to bind (port 0: any free one)")->capture_default_str();
  app.add_option("--key-file", keyFile,
                 "pre-shared key: hex on one line, mode 0600 ((umask 077; openssl rand -hex 32 > key))");
  app.add_flag("--insecure", insecure, "run without authentication (no key file)");
  app.add_option("--config", configFile, "YAML settings (docs/protocol.md)");
  int maxSessions = 0;
  app.add_option("--max-sessions", maxSessions, "sessions at once (overrides the settings file; default 64)")
      ->check(CLI::Range(1, 100000));
  int maxPerSource = 0;
  app.add_option("--max-sessions-per-source", maxPerSource,
                 "sessions at once from one address or DDS client (overrides the settings file; default 16)")
      ->check(CLI::Range(1, 100000));
  bool staticWorld = false;
  app.add_flag("--static-world", staticWorld,
               "promise that no obstacle moves (obstacle moves are refused): clients keep guiding from their "
               "cached window over a silent link (docs/protocol.md)");
  std::string viewAddr;
  app.add_option("--view", viewAddr, "serve the overview page of all sessions on HOST:PORT (docs/view.md)");
  std::string viewToken;
  const auto* viewTokenOption =
      app.add_option("--view-token", viewToken,
                     "the token the overview's pages must carry (16-256 of A-Z a-z 0-9 - . _ ~); "
                     "off loopback a random one when not given");
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  ariadne::netsim::ImpairmentOptions impair;
  ariadne::netsim::addImpairmentOptions(app, impair);
  if (const auto code = ariadne::parseCommandLine(app, argc, argv, "ariadne-server")) return *code;
  ariadne::startLogging(levelGiven, level);  // on stderr: stdout is the report's
  spdlog::set_pattern("[%H:%M:%S.%e] [server] [%l] %v");
  try {
    ariadne::server::ServerConfig cfg;
    const auto [host, port] = ariadne::splitHostPort("--listen", listen, true);
    cfg.transport.kind = ariadne::wire::transportKindOf(transport);
    cfg.transport.host = host;
    cfg.transport.port = port;
    cfg.transport.dds_domain = domain;
    if (!configFile.empty()) cfg = ariadne::server::ServerConfig::load(configFile, cfg);
    if (maxSessions > 0) cfg.max_sessions = maxSessions;
    if (maxPerSource > 0) cfg.max_sessions_per_source = maxPerSource;
    if (staticWorld) cfg.static_world = true;
    cfg.view = viewAddr;
    if (viewTokenOption->count() > 0 && viewToken.empty()) throw std::invalid_argument("--view-token: empty");
    if (!viewToken.empty() && viewAddr.empty()) throw std::invalid_argument("--view-token needs --view HOST:PORT");
    cfg.view_token = viewToken;
    cfg.key = ariadne::wire::keyOption(keyFile, insecure);
    cfg.impairment = ariadne::netsim::finishImpairment(impair);
    if (!cfg.key) spdlog::warn("--insecure: datagrams are not authenticated");
    const ariadne::Scene scene = ariadne::kautham::loadAnyScene(scenePath, models);
    for (const std::string& w : scene.warnings) spdlog::warn("{}", w);
    // Planning comes first and can take seconds (a deep 3-D scene): say so before it starts.
    spdlog::info("planning {} (max-depth {}) before serving it", scene.name, scene.planner.max_depth);
    ariadne::server::PlanningServer server(scene, scenePath, cfg);
    if (cfg.transport.kind == ariadne::wire::TransportKind::Udp)
      std::cout << "listening on " << host << ":" << server.port() << std::endl;
    else std::cout << "serving " << scene.name << " on " << server.describe() << std::endl;
    if (!cfg.view.empty()) std::cout << "overview on " << server.viewUrl() << std::endl;
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    server.run(g_stop);
    const auto t = server.totals();
    std::cout << "stopped: sessions " << t.sessions << ", poses " << t.poses << ", windows " << t.windows
              << ", dropped forged " << t.forged << " replayed " << t.replayed << " malformed " << t.malformed
              << " oversized " << t.oversized << ", refused " << t.refused << ", challenged " << t.challenges
              << std::endl;
  } catch (const ariadne::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "ariadne-server: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ariadne-server: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
