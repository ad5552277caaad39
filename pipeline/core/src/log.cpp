#include "autogdm/pipeline/log.hpp"

#include <iostream>

namespace autogdm {

void Log::open_file(const std::filesystem::path& path) {
  std::filesystem::create_directories(path.parent_path());
  file_.open(path, std::ios::app);
}

void Log::info(const std::string& message) {
  write(stage_ + ": " + message);
}
void Log::warn(const std::string& message) {
  write(stage_ + ": warning: " + message);
}

void Log::error_to_file(const std::string& message) {
  if (file_) file_ << stage_ << ": error: " << message << '\n' << std::flush;
}

double Log::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Log::write(const std::string& line) {
  std::cerr << line << '\n';
  if (file_) file_ << line << '\n' << std::flush;
}

}  // namespace autogdm
