#include "ariadne/common/error.h"
#include "ariadne/common/yaml_numbers.h"
#include "ariadne/server/server.h"

namespace ariadne::server {

ServerConfig ServerConfig::load(const std::string& path, ServerConfig c) {
  forEachYamlNumber(path, "server configuration", [&](const std::string& field, int line, const YamlNumber& n) {
    auto number = [&](double lo, double hi) {
      const double v = n.real();
      if (!(v >= lo && v <= hi))
        throw InputError(path, line,
                         field + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "]");
      return v;
    };
    auto integer = [&](long long lo, long long hi) {  // counts: 4.9 is refused, not cut to 4
      const long long v = n.integer();
      if (v < lo || v > hi)
        throw InputError(path, line,
                         field + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "]");
      return v;
    };
    if (field == "window_ahead") c.window_ahead = int(integer(1, 4096));
    else if (field == "window_refresh") c.window_refresh = int(integer(1, 4096));
    else if (field == "window_margin") c.window_margin = number(1, 100);
    else if (field == "window_max_cells") c.window_max_cells = int(integer(1, 4096));
    else if (field == "static_world") c.static_world = n.flag();
    else if (field == "resend_ms") c.resend_ms = number(1, 60000);
    else if (field == "slice_step_deg") c.slice_step_deg = number(0.1, 180);
    else if (field == "session_timeout_s") c.session_timeout_s = number(0.1, 86400);
    else if (field == "max_sessions") c.max_sessions = int(integer(1, 100000));
    else if (field == "max_sessions_per_source") c.max_sessions_per_source = int(integer(1, 100000));
    else if (field == "update_period_us") c.update_period_us = std::uint32_t(integer(100, 10'000'000));
    else throw InputError(path, line, "unknown setting '" + field + "'");
  });
  if (c.window_refresh > c.window_ahead) throw InputError(path, 0, "window_refresh must not exceed window_ahead");
  if (c.window_max_cells < c.window_ahead) throw InputError(path, 0, "window_max_cells must not be below window_ahead");
  return c;
}

}  // namespace ariadne::server
