#pragma once
// HOST:PORT as the tools take it: "127.0.0.1:7700", "[::1]:7700".
#include <cstdint>
#include <string>
#include <utility>

namespace ariadne {

// Throws std::invalid_argument naming `option` and the bad part. Port 0 only when allow_zero.
std::pair<std::string, std::uint16_t> splitHostPort(const std::string& option, const std::string& s,
                                                    bool allow_zero = false);

}  // namespace ariadne
