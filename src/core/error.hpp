// Errors that name where bad input came from.
//
// Contract: every error caused by input (files, lines, config keys, frames) is
// reported as an InputError whose what() reads "FILE:LINE: message" (or
// "FILE: message" when there is no line, "FILE: key 'K': message" for config
// keys). Start-up code lets it propagate to main, which prints it and exits
// non-zero; steady-state code counts it and carries on.
#pragma once

#include <stdexcept>
#include <string>

namespace travd {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, const std::string& message)
      : std::runtime_error(format(file, line, message)), file_(std::move(file)), line_(line) {}
  InputError(std::string file, const std::string& message) : InputError(std::move(file), 0, message) {}

  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] int line() const { return line_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& message) {
    return line > 0 ? file + ":" + std::to_string(line) + ": " + message : file + ": " + message;
  }
  std::string file_;
  int line_;
};

}  // namespace travd
