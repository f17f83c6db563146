#pragma once
// Where the command-line tools write their reports: a file, or standard output for "-".
#include <fstream>
#include <iostream>
#include <string>

namespace ariadne {

// False when the file cannot be written.
inline bool writeReport(const std::string& path, const std::string& text) {
  if (path == "-") {
    std::cout << text << std::flush;
    return true;
  }
  std::ofstream out(path, std::ios::binary);
  out << text;
  return static_cast<bool>(out);
}

}  // namespace ariadne
