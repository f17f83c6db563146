#pragma once
// What every Ariadne tool's command line shares (header only: the tools link CLI11 and spdlog):
// --version, and logs on stderr, so that stdout holds only the tool's own output (a report, the
// JSON of --json -), at a --log-level checked against spdlog's names; without the option,
// SPDLOG_LEVEL (spdlog's own variable, e.g. SPDLOG_LEVEL=debug) is honoured.
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "ariadne/common/version.h"

namespace ariadne {

inline constexpr const char* kProjectVersion = ARIADNE_VERSION;  // the project's, from CMake

// --version prints "<tool> <project version><more>" (e.g. the protocol version) and exits 0.
inline void addVersion(CLI::App& app, const std::string& tool, const std::string& more = "") {
  app.set_version_flag("--version", tool + " " + kProjectVersion + more);
}

// --log-level: trace, debug, info, warn, error, critical or off; anything else is a parse error.
inline CLI::Option* addLogLevel(CLI::App& app, std::string& level) {
  return app.add_option("--log-level", level, "trace, debug, info, warn, error, critical or off (else SPDLOG_LEVEL)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
}

// Parses the command line: nullopt to go on, else the exit code. --help and --version print and
// give 0; an option CLI11 refuses is bad input: "<tool>: <what>" on stderr (and the help, when
// asked), 2.
inline std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv, const std::string& tool,
                                           bool help = false) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << tool << ": " << e.what() << "\n" << (help ? app.help() : std::string());
    return 2;
  }
  return std::nullopt;
}

// After parsing: logs to stderr, at the level given, else SPDLOG_LEVEL's, else `level`'s default.
inline void startLogging(const CLI::Option* given, const std::string& level) {
  auto logger = spdlog::stderr_color_mt("ariadne");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(level));
  if (given == nullptr || given->count() == 0) spdlog::cfg::load_env_levels();
}

// After parsing: an option renamed in a later version (`old`, a hidden option) still works, with
// a deprecation line on stderr; given beside its new name it is bad input (std::invalid_argument).
template <class T>
void takeDeprecated(const CLI::App& app, const std::string& old, const std::string& now, const T& oldValue, T& value) {
  if (app.count(old) == 0) return;
  if (app.count(now) > 0) throw std::invalid_argument(old + " and " + now + " are one option: give " + now + " only");
  std::fprintf(stderr, "warning: %s is deprecated, use %s\n", old.c_str(), now.c_str());
  value = oldValue;
}

}  // namespace ariadne
