// ariadne-client (--server HOST:PORT | --transport dds --scene-name NAME [--dds-domain N])
//                --device sim|mouse|NAME | --device-plugin PATH [--device-options TEXT]
//                [--device-faults PLAN] [--on-device-fault exit|wait]
//                [--view HOST:PORT [--view-token T]] [--method channels] [--key-file K | --insecure]
//                [--until-goal] [--json report.json] [--seconds S] [--scene S.xml] [--goal-at T:x,y[,z]]
//                [--pose-coding every|deadband [--deadband-weber K] [--keepalive-ms MS]]
// The haptic client (docs/protocol.md): the simulated device and operator in the 1 kHz loop,
// guidance from the server's channel windows. Exit 0 done, 2 bad input or refused (a device
// plug-in not found or refused included), 1 no server, 5 the device failed (cannot be opened, or
// failed in the run with --on-device-fault exit).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>
#include <sstream>

#include "ariadne/common/tool.h"
#include "ariadne/kautham/problem.h"
#include "ariadne/wire/version.h"
#include "ariadne/guidance/options.h"
#include "ariadne/common/error.h"
#include "ariadne/common/output.h"
#include "ariadne/client/client.h"
#include "ariadne/common/address.h"
#include "ariadne/wire/convert.h"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

ariadne::client::GoalChange parseGoalAt(const std::string& s) {
  const auto colon = s.find(':');
  if (colon == std::string::npos) throw std::invalid_argument("--goal-at: expected T:x,y[,z], got '" + s + "'");
  ariadne::client::GoalChange g;
  std::vector<double> v;
  try {
    g.at_s = std::stod(s.substr(0, colon));
    std::stringstream in(s.substr(colon + 1));
    for (std::string part; std::getline(in, part, ',');) v.push_back(std::stod(part));
  } catch (const std::exception&) {
    throw std::invalid_argument("--goal-at: not numbers in '" + s + "'");
  }
  if (v.size() < 2 || v.size() > 3)
    throw std::invalid_argument("--goal-at: expected 2 or 3 coordinates in '" + s + "'");
  for (std::size_t a = 0; a < v.size(); ++a) g.goal[long(a)] = v[a];
  return g;
}
// "T:I:x,y[,z]"
ariadne::client::ObstacleMove parseObstacleAt(const std::string& s) {
  const auto c1 = s.find(':');
  const auto c2 = c1 == std::string::npos ? std::string::npos : s.find(':', c1 + 1);
  if (c2 == std::string::npos) throw std::invalid_argument("--obstacle-at: expected T:INDEX:x,y[,z], got '" + s + "'");
  ariadne::client::ObstacleMove m;
  int index = -1;
  try {
    m.at_s = std::stod(s.substr(0, c1));
    index = std::stoi(s.substr(c1 + 1, c2 - c1 - 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("--obstacle-at: not numbers in '" + s + "'");
  }
  if (index < 0) throw std::invalid_argument("--obstacle-at: negative obstacle index in '" + s + "'");
  m.obstacle = std::uint32_t(index);
  m.xyz = parseGoalAt(s.substr(0, c1) + ":" + s.substr(c2 + 1)).goal;
  return m;
}
// The options of docs/protocol.md, Pose coding; the settings are checked by HapticClient.
struct PoseCodingOptions {
  std::string coding;
  double keepalive_ms = 0;
  void finish(ariadne::client::PoseCodingConfig& c) const {
    c.coding = ariadne::client::poseCodingOf(coding);
    c.keepalive_s = keepalive_ms * 1e-3;
  }
};

void addPoseCodingOptions(CLI::App& app, ariadne::client::PoseCodingConfig& c, PoseCodingOptions& o) {
  o.coding = ariadne::client::toString(c.coding);
  o.keepalive_ms = c.keepalive_s * 1e3;
  app.add_option("--pose-coding", o.coding,
                 "every (a pose each 4 ms) or deadband (a pose when the hand leaves the perceptual deadband, "
                 "and a keep-alive; docs/protocol.md)")
      ->capture_default_str();
  app.add_option("--deadband-weber", c.weber, "velocity deadband as a share of the last sent speed")
      ->capture_default_str();
  app.add_option("--deadband-floor", c.velocity_floor, "least velocity deadband, scene m/s")->capture_default_str();
  app.add_option("--deadband-drift", c.drift, "scene metres the hand may stray from the extrapolation")
      ->capture_default_str();
  app.add_option("--keepalive-ms", o.keepalive_ms, "the longest gap between poses with deadband coding")
      ->capture_default_str();
}

// The device and what to do when it fails (docs/devices.md); checked by HapticClient.
struct DeviceOptions {
  std::string device = "sim", on_fault = "exit";
  CLI::Option* device_given = nullptr;
  void finish(ariadne::client::ClientConfig& c) const {
    if (!c.device_plugin.empty() && device_given->count() == 0) {
      c.device = ariadne::client::DeviceKind::Plugin;
    } else {
      c.device = ariadne::client::deviceKindOf(device);
      if (c.device == ariadne::client::DeviceKind::Plugin) c.device_name = device;
    }
    c.on_device_fault = ariadne::client::deviceFaultPolicyOf(on_fault);
  }
};

void addDeviceOptions(CLI::App& app, ariadne::client::ClientConfig& c, DeviceOptions& o) {
  o.device_given = app.add_option("--device", o.device,
                                  "the device: sim (the simulated Omni and operator, a plug-in), mouse (the view's "
                                  "mouse drives the user; the force is shown, not felt; needs --view) or the name of "
                                  "a device plug-in, libariadne_device_NAME.so on ARIADNE_DEVICE_PATH or in "
                                  "lib/ariadne/devices (docs/devices.md)")
                       ->capture_default_str();
  app.add_option("--device-plugin", c.device_plugin, "a device plug-in's file, instead of --device NAME");
  app.add_option("--device-options", c.device_options,
                 "the plug-in's own options (sim: paced, mass=KG; comma-separated)");
  app.add_option("--device-faults", c.device_faults,
                 "faults the device injects (tests, drills): KIND@TICK[,...] with KIND fault, disconnect, nan, "
                 "range, motor (the force refused), stall (a device that paces the loop) or return (docs/devices.md)");
  app.add_option("--on-device-fault", o.on_fault,
                 "when the device fails (the force is zeroed at once): exit (the run ends, exit code 5) or wait "
                 "(zero force until it reads well again, then guidance fades back in)")
      ->capture_default_str();
}
// How long the run lasts, when it ends, and its trace.
void addRunOptions(CLI::App& app, ariadne::client::ClientConfig& cfg) {
  app.add_flag("--until-goal", cfg.until_goal, "stop when the goal is reached (exit 3 when it was not)");
  app.add_option("--seconds", cfg.max_seconds, "stop after this long")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--handshake-timeout", cfg.handshake_timeout_s, "seconds for the first session to open")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--trace", cfg.trace,
                 "write the run as CSV to FILE (time, device and proxy position, force sent, the method's and the "
                 "contact's forces, fade, cell, guidance state, link), off the real-time thread");
  app.add_option("--trace-rate", cfg.trace_rate_hz, "rows per second of --trace")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  app.add_option("--record", cfg.record,
                 "record the whole session to FILE (every tick's reading and force, the windows and worlds it "
                 "rendered from, the requests) for ariadne-replay (docs/record.md)");
}
// The run's one line and its report; the exit code: 5 when the device failed and ended the run
// (--on-device-fault exit), 3 when --until-goal was asked and the goal was not reached, else 0.
int finish(const nlohmann::json& report, const std::string& jsonPath, bool untilGoal) {
  std::ostream& human = jsonPath == "-" ? std::cerr : std::cout;
  human << "completed " << report["completed"] << ", collisions " << report["collisions"] << ", time "
        << report["time_s"] << " s, rtt p50 " << report["link"]["rtt_p50_us"] << " us, channel updates "
        << report["channel_updates"] << "\n";
  if (!jsonPath.empty() && !ariadne::writeReport(jsonPath, report.dump(2) + "\n")) {
    std::cerr << "ariadne-client: cannot write " << jsonPath << "\n";
    return 2;
  }
  if (report["device_faults"]["ended_run"].get<bool>()) return 5;
  return untilGoal && !report["completed"].get<bool>() ? 3 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Ariadne haptic client: the 1 kHz guidance loop fed by the planning server."};
  ariadne::addVersion(app, "ariadne-client", " (protocol " + std::to_string(ariadne::wire::kProtocolVersion) + ")");
  std::string serverAddr, keyFile, jsonPath, level = "info";
  std::vector<std::string> goalAt, obstacleAt;
  bool insecure = false;
  ariadne::client::ClientConfig cfg;
  std::string transport = "udp", method = "channels";
  app.add_option("--server", serverAddr, "HOST:PORT of the planning server (udp)");
  app.add_option("--transport", transport, "udp or dds")->check(CLI::IsMember({"udp", "dds"}))->capture_default_str();
  app.add_option("--scene-name", cfg.transport.scene_name, "the scene whose server to find (dds)");
  app.add_option("--dds-domain", cfg.transport.dds_domain, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  DeviceOptions deviceOptions;
  addDeviceOptions(app, cfg, deviceOptions);
  app.add_option("--view", cfg.view, "serve the live view on HOST:PORT (e.g. 127.0.0.1:8080; docs/view.md)");
  const auto* viewToken = app.add_option("--view-token", cfg.view_token,
                                         "the token the view's pages must carry (16-256 of A-Z a-z 0-9 - . _ ~); "
                                         "off loopback a random one when not given");
  app.add_option("--method", method, "none, path, balls or channels")->capture_default_str();
  app.add_option("--key-file", keyFile, "pre-shared key: hex on one line");
  app.add_flag("--insecure", insecure, "run without authentication");
  addRunOptions(app, cfg);
  app.add_option("--json", jsonPath, "write the report to FILE, or - for standard output");
  app.add_option("--scene", cfg.scene_file, "the scene file (default: the one the server names)");
  app.add_option("--models", cfg.model_dirs, ariadne::kautham::kModelsHelp);
  app.add_option("--goal-at", goalAt, "ask for a new goal T seconds in: T:x,y[,z] (repeatable)");
  app.add_option("--obstacle-at", obstacleAt, "ask for obstacle I to move to x,y[,z] T seconds in: T:I:x,y[,z]");
  std::string contact = "on";
  app.add_option("--contact", contact,
                 "contact forces from the obstacles: on (a proxy keeps the robot out of them, "
                 "the hand feels the walls) or off (obstacles are only counted)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  ariadne::guidance::ClearanceOptions clearance;
  ariadne::guidance::addClearanceOptions(app, clearance);
  std::string operatorFile;
  app.add_option("--operator", operatorFile, "YAML file of simulated-operator parameters");
  app.add_option("--seed", cfg.seed, "the simulated operator's seed")->capture_default_str();
  app.add_option("--fade", cfg.watchdog.fade_s, "seconds over which guidance fades when the link goes quiet")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--link-timeout", cfg.watchdog.timeout_s, "seconds of silence before the fade starts")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  PoseCodingOptions poseCoding;
  addPoseCodingOptions(app, cfg.pose_coding, poseCoding);
  bool noRealtime = false;
  app.add_flag("--no-realtime", noRealtime, "do not ask for SCHED_FIFO and mlockall");
  app.add_option("--protocol-version", cfg.protocol_version, "speak another protocol version (tests)")->group("");
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  ariadne::netsim::ImpairmentOptions impair;
  ariadne::netsim::addImpairmentOptions(app, impair);
  if (const auto code = ariadne::parseCommandLine(app, argc, argv, "ariadne-client")) return *code;
  ariadne::startLogging(levelGiven, level);  // on stderr: stdout is the report's
  spdlog::set_pattern("[%H:%M:%S.%e] [client] [%l] %v");
  try {
    if (viewToken->count() > 0 && cfg.view_token.empty()) throw std::invalid_argument("--view-token: empty");
    deviceOptions.finish(cfg);
    cfg.method = ariadne::wire::methodOf(method);
    poseCoding.finish(cfg.pose_coding);
    cfg.transport.kind = ariadne::wire::transportKindOf(transport);
    if (cfg.transport.kind == ariadne::wire::TransportKind::Udp) {
      if (serverAddr.empty()) throw std::invalid_argument("--server HOST:PORT is required over udp");
      std::tie(cfg.transport.host, cfg.transport.port) = ariadne::splitHostPort("--server", serverAddr);
    } else if (cfg.transport.scene_name.empty()) {
      throw std::invalid_argument("--transport dds needs --scene-name NAME (the scene whose server to find)");
    }
    for (const auto& g : goalAt) cfg.goal_changes.push_back(parseGoalAt(g));
    for (const auto& o : obstacleAt) cfg.obstacle_moves.push_back(parseObstacleAt(o));
    cfg.realtime = !noRealtime;
    cfg.contact = contact == "on";
    cfg.wall_reach = clearance.wall_reach;
    cfg.paper_local_paths = clearance.paperLocalPaths();
    if (!operatorFile.empty()) cfg.op = ariadne::haptic::OperatorParams::load(operatorFile, cfg.op);
    cfg.key = ariadne::wire::keyOption(keyFile, insecure);
    cfg.impairment = ariadne::netsim::finishImpairment(impair);
    if (!cfg.key) spdlog::warn("--insecure: datagrams are not authenticated");
    ariadne::client::HapticClient client(cfg);
    if (!cfg.view.empty()) std::cout << "view on " << client.viewUrl() << std::endl;
    client.connect();
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    return finish(client.run(g_stop), jsonPath, cfg.until_goal);
  } catch (const ariadne::client::ClientRefused& e) {
    std::cerr << "ariadne-client: " << e.what() << "\n";
    return 2;
  } catch (const ariadne::haptic::DevicePluginError& e) {
    std::cerr << "ariadne-client: " << e.what() << "\n";
    return 2;
  } catch (const ariadne::haptic::DeviceError& e) {
    std::cerr << "ariadne-client: " << e.what() << "\n";
    return 5;
  } catch (const ariadne::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "ariadne-client: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ariadne-client: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
