#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "../controller.hpp"
#include "../controllers/params.hpp"
#include "autogdm/controller_abi.h"

namespace autogdm {

// A dlopen'ed plug-in library (benchmark/include/autogdm/controller_abi.h), checked once: the
// symbol exists, the ABI version matches, the table is complete.
class PluginLibrary {
 public:
  explicit PluginLibrary(const std::filesystem::path& path);
  ~PluginLibrary();
  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;

  const autogdm_controller_api& api() const { return *api_; }
  const std::filesystem::path& path() const { return path_; }
  std::vector<ParamSpec> parameters() const;

 private:
  std::filesystem::path path_;
  void* handle_ = nullptr;
  const autogdm_controller_api* api_ = nullptr;
};

// The Controller interface over a plug-in library. With step_timeout > 0 each step call is
// guarded by SIGALRM, which ends the process: only for use inside an isolated child process.
class LibController : public Controller {
 public:
  LibController(std::shared_ptr<const PluginLibrary> library, std::string params_json,
                double step_timeout);
  ~LibController() override;
  void begin(const RunInfo& info) override;
  void step(std::span<const Observation> observations, std::span<Command> commands) override;

 private:
  void release();
  std::shared_ptr<const PluginLibrary> library_;
  std::string params_json_;
  double step_timeout_;
  void* state_ = nullptr;
  std::vector<autogdm_observation> obs_;
  std::vector<std::vector<autogdm_neighbour>> neighbours_;
  std::vector<autogdm_command> commands_;
};

// Runs `work` in a forked child process and returns what it returns; a child that dies (signal,
// non-zero exit) or outlives `timeout_s` fails the run with the reason. Exit status 124 means a
// step outlived its limit (LibController's alarm).
struct IsolatedOutcome {
  bool ok = false;
  std::string text;     // work's result when ok
  std::string failure;  // why not
};
IsolatedOutcome run_isolated(const std::function<std::string()>& work, double timeout_s,
                             double step_timeout_s);

}  // namespace autogdm
