#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../controller.hpp"
#include "autogdm/formats/json_file.hpp"
#include "process_limits.hpp"

namespace autogdm {

// The words of an exec: command that name existing files or folders (absolute): what its
// confinement lets it read besides the system's folders.
std::vector<std::string> command_paths(const std::string& command);

struct ExecLimits;

// Runs `command` confined as an exec: controller is (its stdin /dev/null) and returns its stdout
// (at most 1 MiB) when it has exited with status 0 within `timeout_s`; otherwise throws Error
// saying how it ended, with the end of its stderr.
std::string run_confined(const std::string& command, const struct ProcessLimits& limits,
                         double timeout_s);

struct ExecLimits {
  double start_s = 20;  // to start and answer the begin message
  double step_s = 1;    // per step
  double run_s = 600;   // per run, all steps together
  ProcessLimits process;
};

// A controller in another process speaking line-delimited JSON over its stdin and stdout
// (docs/controller-protocol.md): one process per run, started by /bin/sh -c COMMAND in its own
// process group, its stderr in `log`. A crash, a hang past a limit, or a malformed answer throws
// ControllerFailure with the reason and the end of its stderr.
class ExecController : public Controller {
 public:
  ExecController(std::string command, Json params, std::filesystem::path log, ExecLimits limits);
  ~ExecController() override;
  void begin(const RunInfo& info) override;
  void step(std::span<const Observation> observations, std::span<Command> commands) override;
  void end() override;  // tells the process the run is over and reaps it

 private:
  void send(const std::string& line, double t);
  std::string receive(std::chrono::steady_clock::time_point deadline, double t,
                      const std::string& waiting_for, double limit_s);
  [[noreturn]] void fail(const std::string& why);
  void check_quiet(double t);  // fails the run when an unasked-for answer is waiting
  void stop();
  std::string exit_description();

  std::string command_;
  Json params_;
  std::filesystem::path log_;
  ExecLimits limits_;
  std::unique_ptr<RunDirectory> run_dir_;  // outlives the process (stop() ends it first)
  pid_t pid_ = -1;
  int to_child_ = -1, from_child_ = -1;
  std::string buffer_;
  std::chrono::steady_clock::time_point run_deadline_;
  int agents_ = 0;
  std::string message_;  // reused per step
};

}  // namespace autogdm
