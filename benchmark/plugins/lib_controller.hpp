#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "../controller.hpp"
#include "../controllers/params.hpp"
#include "autogdm/controller_abi.h"
#include "host_mailbox.hpp"
#include "host_protocol.hpp"
#include "process_limits.hpp"

namespace autogdm {

// One autogdm-plugin-host process holding a lib: plug-in (plugin_host.cpp). Talks over two pipes
// with deadlines; the process and everything it forked (its process group) die with this object.
class PluginHost {
 public:
  // Starts the host and waits up to start_timeout_s for its hello. Throws ControllerFailure.
  PluginHost(const std::filesystem::path& library, const std::filesystem::path& log,
             const ProcessLimits& limits, double start_timeout_s);
  ~PluginHost();
  PluginHost(const PluginHost&) = delete;
  PluginHost& operator=(const PluginHost&) = delete;

  const std::string& name() const { return name_; }
  const std::string& parameters_json() const { return parameters_json_; }
  bool has_parameters() const { return has_parameters_; }
  // Sends a framed message and waits for one answer of tag `expected` until `deadline`; an 'E'
  // answer, a time-out, an exit or anything malformed throws ControllerFailure saying which.
  // `what` names the request in a failure's message (built only then). The payload returned is
  // valid until the next request.
  using Describe = std::function<std::string()>;
  std::string_view request(const std::string& message, char expected,
                           std::chrono::steady_clock::time_point deadline, const Describe& what,
                           double limit_s);
  void end();  // asks the host to destroy its state and exit

 private:
  [[noreturn]] void fail(const std::string& why);
  [[noreturn]] void time_out(const Describe& what, double limit_s);
  std::string exit_description();
  void stop();
  void check_pipe_is_quiet();
  void send_on_pipe(const std::string& message, const Describe& what);
  std::string receive_on_pipe(std::chrono::steady_clock::time_point deadline, const Describe& what,
                              double limit_s);
  uint32_t message_length(const std::string& framed, const Describe& what);
  std::string_view unframe(const std::string& framed, char expected, const Describe& what);
  std::filesystem::path library_, log_;
  std::unique_ptr<RunDirectory> run_dir_;  // outlives the process (stop() ends it first)
  pid_t pid_ = -1;                         // the host (a reaper leading its own process group)
  int to_host_ = -1, from_host_ = -1;
  void* mapping_ = nullptr;  // the shared memory of host_mailbox.hpp, when there is one
  host::Mailbox box_;
  uint32_t posted_ = 0, answered_ = 0;  // the last request's number, the last answer's
  std::string received_;                // the last answer, framed
  std::string name_, parameters_json_;
  bool has_parameters_ = false;
};

// A lib: plug-in library (benchmark/include/autogdm/controller_abi.h), checked when the spec is
// parsed by loading it in a host process (never in bench): the symbol exists, the ABI version
// matches, the table is complete, and loading it neither crashes, exits nor hangs.
class PluginLibrary {
 public:
  explicit PluginLibrary(const std::filesystem::path& path);
  ~PluginLibrary();
  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;
  const std::filesystem::path& path() const { return path_; }
  const std::string& name() const { return name_; }
  std::vector<ParamSpec> parameters() const;
  // --lib-isolation none: the library loaded into this process (once, on first use), for a
  // function call per step. Its code then runs inside bench: only for trusted plug-ins.
  const autogdm_controller_api& in_process() const;

 private:
  std::filesystem::path path_;
  std::string name_, parameters_json_;
  bool has_parameters_ = false;
  mutable std::mutex mutex_;
  mutable void* handle_ = nullptr;
  mutable const autogdm_controller_api* api_ = nullptr;
};

// The Controller interface over a plug-in in its own host process: each step's observations go
// there and its commands come back, within step_timeout (the whole run within run_timeout). The
// simulation and the scores stay in bench, out of the plug-in's reach.
class LibController : public Controller {
 public:
  LibController(std::shared_ptr<const PluginLibrary> library, std::string params_json,
                std::filesystem::path log, double step_timeout, double run_timeout,
                double start_timeout, ProcessLimits limits);
  ~LibController() override;
  void begin(const RunInfo& info) override;
  void step(std::span<const Observation> observations, std::span<Command> commands) override;
  void end() override;

 private:
  std::shared_ptr<const PluginLibrary> library_;
  std::string params_json_;
  std::filesystem::path log_;
  double step_timeout_, run_timeout_, start_timeout_;
  ProcessLimits limits_;
  std::unique_ptr<PluginHost> host_;
  std::chrono::steady_clock::time_point run_deadline_;
  uint32_t sequence_ = 0;
  host::Writer step_message_{'S'};
};

// --lib-isolation none: the plug-in's functions called in this process, no time limits.
class InProcessLibController : public Controller {
 public:
  InProcessLibController(std::shared_ptr<const PluginLibrary> library, std::string params_json);
  ~InProcessLibController() override;
  void begin(const RunInfo& info) override;
  void step(std::span<const Observation> observations, std::span<Command> commands) override;

 private:
  void release();
  std::shared_ptr<const PluginLibrary> library_;
  std::string params_json_;
  void* state_ = nullptr;
  std::vector<autogdm_observation> obs_;
  std::vector<std::vector<autogdm_neighbour>> neighbours_;
  std::vector<autogdm_command> commands_;
};

// What of the plug-in confinement (confinement.hpp) this machine does not give: empty when all of
// it holds; asked of autogdm-plugin-host --check once per process.
std::string confinement_gaps();

// Where autogdm-plugin-host is: $AUTOGDM_PLUGIN_HOST, beside the running tool, or this build's.
std::filesystem::path plugin_host_path();

}  // namespace autogdm
