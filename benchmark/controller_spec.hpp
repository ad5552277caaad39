#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "controller.hpp"
#include "controllers/params.hpp"
#include "plugins/exec_controller.hpp"
#include "plugins/lib_controller.hpp"

namespace autogdm {

class PluginLibrary;
class PythonControllerSource;

// Per-run details a controller may need besides RunInfo.
struct RunContext {
  std::filesystem::path log;  // where an exec: controller's stderr goes
  double step_timeout = 1;    // lib: and exec:, per answer
  double run_timeout = 600;
  double start_timeout = 20;
  ProcessLimits limits;         // lib: and exec: processes
  bool lib_in_process = false;  // --lib-isolation none
};

// One --controller argument, parsed and checked before any run starts:
//   NAME[:PRESET][:PARAMS.json]   a built-in (autogdm bench --list)
//   lib:PATH.so[:PARAMS.json]     a plug-in library (controller_abi.h)
//   exec:COMMAND                  a process speaking the line-JSON protocol
//   py:FILE.py[:CLASS][:PARAMS.json]  a Python class run in-process (docs/python.md)
// optionally prefixed with LABEL= to name it in the reports.
struct ControllerSpec {
  enum class Kind { kBuiltin, kLib, kExec, kPython };
  std::string label;
  std::string text;  // as given
  Kind kind = Kind::kBuiltin;
  std::string builtin;
  Params params;                      // built-ins: resolved values
  Json params_json = Json::object();  // plug-ins: what PARAMS.json held
  std::vector<ParamSpec> param_specs;
  std::shared_ptr<const PluginLibrary> library;
  std::shared_ptr<const PythonControllerSource> python;
  std::string command;

  Json describe() const;  // for summary.json
  // A description an earlier report recorded (bench merge): describe() returns it as it is, and
  // the spec cannot make a controller.
  Json recorded;
  std::unique_ptr<Controller> make(const RunContext& context) const;
  // Called after a run that finished: lets an exec: process exit cleanly, calls a py: end().
  static void finish(Controller& controller);
};

ControllerSpec parse_controller_spec(const std::string& text);

}  // namespace autogdm
