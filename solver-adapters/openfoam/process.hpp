#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace autogdm {

struct ProcessResult {
  int exit_code = -1;  // -1 when killed
  int signal = 0;      // the signal that ended it, if any
  bool timed_out = false;
  double seconds = 0;
};

// Runs a program in its own process group with stdout and stderr appended to `log`, killing the
// whole group (mpirun and its ranks too) when `timeout_s` passes. `poll`, when given, is called
// about every 100 ms while the program runs (a solve watches its written fields with it); an
// exception from it kills the group and is passed on.
ProcessResult run_process(const std::vector<std::string>& args, const std::filesystem::path& cwd,
                          const std::filesystem::path& log, double timeout_s,
                          const std::map<std::string, std::string>& env = {},
                          const std::function<void()>& poll = {});

}  // namespace autogdm
