// Fuzz target: the YAML settings loaders (common/include/ariadne/common/yaml_numbers.h): the
// server's --config (ServerConfig::load) and the client's --operator file (OperatorParams::load).
// The input is written to one temporary file per process, rewritten for every input, and both
// loaders read it. ariadne::InputError is the one expected error; settings that load are valid.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "ariadne/common/error.h"
#include "ariadne/haptic/operator.h"
#include "ariadne/server/server.h"
#include "fuzz_check.h"

using namespace ariadne;

namespace {

const std::string& tempPath() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    std::string p = std::string(dir && *dir ? dir : "/tmp") + "/ariadne_fuzz_yaml_" + std::to_string(getpid()) +
                    ".yaml";
    std::atexit([] { std::remove(tempPath().c_str()); });
    return p;
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = tempPath();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    FUZZ_CHECK(out.good());
  }
  try {
    const server::ServerConfig c = server::ServerConfig::load(path, {});
    FUZZ_CHECK(c.window_ahead >= 1 && c.window_ahead <= 4096);
    FUZZ_CHECK(c.window_refresh >= 1 && c.window_refresh <= c.window_ahead);
    FUZZ_CHECK(c.resend_ms >= 1 && c.resend_ms <= 60000);
    FUZZ_CHECK(c.session_timeout_s >= 0.1 && c.session_timeout_s <= 86400);
    FUZZ_CHECK(c.max_sessions >= 1 && c.max_sessions <= 100000);
    FUZZ_CHECK(c.update_period_us >= 100 && c.update_period_us <= 10'000'000);
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == path);
  }
  try {
    const haptic::OperatorParams p = haptic::OperatorParams::load(path, {});
    try {
      p.validate();
    } catch (const std::invalid_argument&) {
      FUZZ_CHECK(!"OperatorParams::load returned parameters that do not validate");
    }
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == path);
  }
  return 0;
}
