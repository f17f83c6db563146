// ariadne-linktest --server HOST:PORT | --scene-name NAME  [--transport udp|dds] --clients N --rate HZ
//                  --seconds S [--key-file K | --insecure] [--loss P --delay-ms D --jitter-ms J
//                  --reorder P --duplicate P --corrupt P --outage T:D] [--json FILE|-]
//                  [--require EXPR ...] [--threads T] [--server-pid PID] [--dds-domain D]
// Loads a running planning server with N real sessions (docs/operations.md). Exit codes:
// 0 every requirement held, 1 could not run, 2 bad input, 3 a requirement failed,
// 4 some sessions never opened.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>

#include "ariadne/common/tool.h"
#include "ariadne/wire/version.h"
#include "ariadne/common/address.h"
#include "ariadne/common/output.h"
#include "ariadne/linktest/linktest.h"
#include "ariadne/wire/convert.h"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

// The requirements judged against the report, the human lines and the report written; the exit code.
int judge(nlohmann::json& report, const std::vector<ariadne::linktest::Requirement>& reqs,
          const ariadne::linktest::LinkTestConfig& cfg, const std::string& jsonPath) {
  using namespace ariadne;
  bool allHeld = true;
  report["requirements"] = nlohmann::json::array();
  for (const auto& r : reqs) {
    const double v = linktest::reportValue(report, r.key);
    const bool held = r.holds(v);
    allHeld = allHeld && held;
    report["requirements"].push_back(
        {{"require", r.text}, {"measured", std::isfinite(v) ? nlohmann::json(v) : nullptr}, {"held", held}});
  }
  const bool allOpened = report["sessions"].get<std::size_t>() == cfg.clients;
  report["passed"] = allHeld && allOpened;
  std::ostream& human = jsonPath == "-" ? std::cerr : std::cout;
  char line[320];
  std::snprintf(line, sizeof line,
                "%zu/%zu sessions, %s, %.0f Hz: sent %llu, received %llu, loss %.4f %%, rtt p50 %.0f p90 %.0f p99 %.0f "
                "max %.0f us, reordered %llu, duplicates %llu",
                report["sessions"].get<std::size_t>(), cfg.clients, wire::toString(cfg.transport), cfg.rate_hz,
                report["sent"].get<unsigned long long>(), report["received"].get<unsigned long long>(),
                100 * report["loss"].get<double>(), report["rtt_us"]["p50"].get<double>(),
                report["rtt_us"]["p90"].get<double>(), report["rtt_us"]["p99"].get<double>(),
                report["rtt_us"]["max"].get<double>(), report["reordered"].get<unsigned long long>(),
                report["duplicates"].get<unsigned long long>());
  human << line << "\n";
  if (report["server_cpu_percent"].is_number())
    human << "server cpu " << int(report["server_cpu_percent"].get<double>()) << " % of one core (pid "
          << report["server_pid"] << "), linktest " << int(report["linktest_cpu_percent"].get<double>()) << " %\n";
  for (const auto& r : report["requirements"])
    human << (r["held"].get<bool>() ? "held:   " : "FAILED: ") << r["require"].get<std::string>() << " (measured "
          << r["measured"] << ")\n";
  if (!allOpened) {
    human << "sessions not opened:";
    for (const auto& [why, n] : report["refused"].items()) human << " " << why << " (" << n << ")";
    human << "\n";
  }
  if (!jsonPath.empty() && !writeReport(jsonPath, report.dump(2) + "\n")) {
    std::cerr << "ariadne-linktest: cannot write " << jsonPath << "\n";
    return linktest::kCannotRun;
  }
  if (!allHeld) return linktest::kRequirementFailed;
  if (!allOpened) return linktest::kSessionsFailed;
  return linktest::kPassed;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace ariadne;
  CLI::App app{"Ariadne link load test: N authenticated sessions stream poses at a running planning server."};
  ariadne::addVersion(app, "ariadne-linktest", " (protocol " + std::to_string(ariadne::wire::kProtocolVersion) + ")");
  linktest::LinkTestConfig cfg;
  std::string serverAddr, keyFile, jsonPath, method = "channels", transport = "udp";
  std::vector<std::string> requires_;
  bool insecure = false, quiet = false;
  app.add_option("--server", serverAddr, "HOST:PORT of the planning server (udp)");
  app.add_option("--scene-name", cfg.scene_name, "the scene whose server to load (dds), by name");
  std::string oldSceneName;  // deprecated spelling: in every other tool --scene is a file
  app.add_option("--scene", oldSceneName, "deprecated: --scene-name")->group("");
  app.add_option("--transport", transport, "udp or dds")->check(CLI::IsMember({"udp", "dds"}))->capture_default_str();
  app.add_option("--dds-domain", cfg.dds_domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--clients", cfg.clients, "sessions to open")->required()->check(CLI::Range(1, 100000));
  app.add_option("--rate", cfg.rate_hz, "poses per second, each session")
      ->check(CLI::Range(0.1, 100000.0))
      ->capture_default_str();
  app.add_option("--seconds", cfg.duration_s, "seconds of streaming")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  double oldDuration = 0;  // deprecated spelling: every tool's run length is --seconds
  app.add_option("--duration", oldDuration, "deprecated: --seconds")->check(CLI::Range(0.1, 86400.0))->group("");
  app.add_option("--key-file", keyFile, "pre-shared key: hex on one line");
  app.add_flag("--insecure", insecure, "run without authentication");
  app.add_option("--method", method, "the guidance method each session asks for")
      ->check(CLI::IsMember({"none", "path", "balls", "channels"}))
      ->capture_default_str();
  app.add_option("--json", jsonPath, "write the report to FILE, or - for standard output");
  app.add_option("--require", requires_, "pass/fail criterion KEY OP NUMBER, e.g. 'rtt_p99_us<2000' (repeatable)");
  app.add_option("--threads", cfg.threads, "sender threads")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--server-pid", cfg.server_pid, "the server's pid, for its CPU (found by port over udp)");
  app.add_option("--handshake-timeout", cfg.handshake_timeout_s, "seconds to open every session")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress line");
  netsim::ImpairmentOptions impair;
  netsim::addImpairmentOptions(app, impair);
  std::vector<linktest::Requirement> reqs;
  std::string level = "warn";
  const auto* levelGiven = ariadne::addLogLevel(app, level);
  try {
    app.parse(argc, argv);
    takeDeprecated(app, "--scene", "--scene-name", oldSceneName, cfg.scene_name);
    takeDeprecated(app, "--duration", "--seconds", oldDuration, cfg.duration_s);
    cfg.transport = wire::transportKindOf(transport);
    if (cfg.transport == wire::TransportKind::Udp) {
      if (serverAddr.empty()) throw std::invalid_argument("--server HOST:PORT is required over udp");
      std::tie(cfg.host, cfg.port) = ariadne::splitHostPort("--server", serverAddr);
    } else if (cfg.scene_name.empty()) {
      throw std::invalid_argument("--transport dds needs --scene-name NAME (the scene whose server to load)");
    }
    for (const auto& r : requires_) reqs.push_back(linktest::Requirement::parse(r));
    cfg.impairment = netsim::finishImpairment(impair);
    cfg.key = wire::keyOption(keyFile, insecure);
    cfg.method = wire::methodOf(method);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const std::exception& e) {  // a parse error or a bad value: the same answer
    std::cerr << "ariadne-linktest: " << e.what() << "\n";
    return linktest::kBadInput;
  }
  ariadne::startLogging(levelGiven, level);  // on stderr: stdout is the report's
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const bool terminal = isatty(STDERR_FILENO) && !quiet;
  nlohmann::json report;
  try {
    if (!cfg.impairment.any()) cfg.impairment.seed = 1;
    if (terminal)
      std::cerr << "ariadne-linktest: " << cfg.clients << " sessions at " << cfg.rate_hz << " Hz for " << cfg.duration_s
                << " s over " << wire::toString(cfg.transport) << " (impairment: " << cfg.impairment.describe()
                << ")\n";
    report = linktest::runLinkTest(
        cfg,
        terminal ? std::function<void(const std::string&)>([](const std::string& l) { std::cerr << l << "\n"; })
                 : std::function<void(const std::string&)>(),
        g_stop);
  } catch (const std::invalid_argument& e) {
    std::cerr << "ariadne-linktest: " << e.what() << "\n";
    return linktest::kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "ariadne-linktest: " << e.what() << "\n";
    return linktest::kCannotRun;
  }
  return judge(report, reqs, cfg, jsonPath);
}
