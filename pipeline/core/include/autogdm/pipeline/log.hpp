#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

namespace autogdm {

// A stage's messages: to stderr (for the person watching) and to DIR/logs/<stage>.log.
class Log {
 public:
  explicit Log(std::string stage) : stage_(std::move(stage)) {}
  void open_file(const std::filesystem::path& path);
  void info(const std::string& message);
  void warn(const std::string& message);
  // The error that ended the stage, into the log file only (the caller prints it): a failed
  // stage's log says why it failed.
  void error_to_file(const std::string& message);
  double elapsed_s() const;

 private:
  void write(const std::string& line);
  std::string stage_;
  std::ofstream file_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace autogdm
