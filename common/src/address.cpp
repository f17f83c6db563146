#include "ariadne/common/address.h"

#include <stdexcept>

namespace ariadne {

std::pair<std::string, std::uint16_t> splitHostPort(const std::string& option, const std::string& s, bool allow_zero) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos) throw std::invalid_argument(option + ": expected HOST:PORT, got '" + s + "'");
  std::string host = s.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  if (host.empty()) throw std::invalid_argument(option + ": no host in '" + s + "'");
  const std::string port = s.substr(colon + 1);
  std::size_t used = 0;
  int p = -1;
  try {
    p = std::stoi(port, &used);
  } catch (const std::exception&) {
  }
  if (used != port.size() || p < (allow_zero ? 0 : 1) || p > 65535)
    throw std::invalid_argument(option + ": bad port '" + port + "' in '" + s + "'");
  return {host, std::uint16_t(p)};
}

}  // namespace ariadne
