#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/stage.hpp"

namespace autogdm::test {

inline std::filesystem::path fixture(const std::string& name) {
  return std::filesystem::path(AUTOGDM_FIXTURES) / name;
}

// A fresh, empty folder under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "autogdm-test-XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command line with the build's bin/ first on PATH.
inline CommandResult run_command(const std::string& command) {
  std::string line = "PATH=\"" + std::string(AUTOGDM_BIN_DIR) + ":$PATH\" " + command + " 2>&1";
  CommandResult result;
  FILE* pipe = popen(line.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Declares, sets and resolves a stage's options as the command line would.
inline OptionSet stage_options(const Stage& stage,
                               std::initializer_list<std::pair<std::string, std::string>> values) {
  OptionSet options(stage.name);
  stage.declare(options);
  for (const auto& [name, text] : values) {
    options.set_text(name, text, OptionSource::kCommandLine);
  }
  stage.resolve(options);
  return options;
}

// The message of the autogdm::Error that f throws, or "no error".
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

inline bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Runs a stage in-process on a folder, options given as on the command line.
inline void run_stage_on(const Stage& stage, const std::filesystem::path& dir,
                         const std::vector<std::pair<std::string, std::string>>& extra = {}) {
  OptionSet o(stage.name);
  stage.declare(o);
  o.set_text(stage.dir_option, dir.string(), OptionSource::kCommandLine);
  for (const auto& [name, text] : extra) o.set_text(name, text, OptionSource::kCommandLine);
  stage.resolve(o);
  Log log(stage.name);
  run_stage(stage, o, log);
}

}  // namespace autogdm::test
