#pragma once
// Setup-time errors. Real-time code never throws; everything that reads outside input does,
// with what went wrong and where (file, line, field), so the CLI can print it and exit 2.
#include <stdexcept>
#include <string>

namespace ariadne {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, std::string message)
      : std::runtime_error(format(file, line, message)),
        file_(std::move(file)),
        line_(line),
        message_(std::move(message)) {}

  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }  // 0 when unknown
  const std::string& message() const noexcept { return message_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& message) {
    std::string out = file.empty() ? std::string("<input>") : file;
    if (line > 0) out += ":" + std::to_string(line);
    return out + ": " + message;
  }
  std::string file_;
  int line_;
  std::string message_;
};

}  // namespace ariadne
