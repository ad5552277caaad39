#pragma once

#include <concepts>
#include <filesystem>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "controller.hpp"
#include "controllers/params.hpp"
#include "plugins/process_limits.hpp"

namespace autogdm {

// Per-run details a controller may need besides RunInfo.
struct RunContext {
  std::filesystem::path log;  // where an exec: controller's stderr goes
  double step_timeout = 1;    // lib: and exec:, per answer
  double run_timeout = 600;
  double start_timeout = 20;
  ProcessLimits limits;         // lib: and exec: processes
  bool lib_in_process = false;  // --lib-isolation none
  bool py_in_host = false;      // --py-isolation host: py: classes confined as exec: programs
};

// A controller source: what one --controller argument names, ready to make a fresh controller
// for each run. Any class with the required members is one; ControllerSpec erases its type, so
// bench, evolve and the reports handle every kind alike (pagmo's problem/algorithm idiom).
//
//   required  std::string kind() const;        "builtin", "lib", "exec", "python", ...
//             Json describe() const;           what summary.json and runs.json record of it
//             std::unique_ptr<Controller> make(const RunContext&) const;
//   optional  std::vector<ParamSpec> parameters() const;   default: none
//             Json parameter_values() const;   the values a run uses; default: {}
//             T with_parameter(const std::string& name, double value) const;
//                                              absent: autogdm evolve refuses the kind
//             std::string name() const;        what evolve records as the controller; default:
//                                              the spec as given
//             std::string failure(const std::string& label, const std::string& message) const;
//                                              a failed run's message; default: as it came
//             void after_run(const std::filesystem::path& log) const;
//                                              after a run that finished; default: nothing
template <class T>
concept ControllerSource = std::copy_constructible<T> && requires(const T& t, const RunContext& c) {
  { t.kind() } -> std::convertible_to<std::string>;
  { t.describe() } -> std::convertible_to<Json>;
  { t.make(c) } -> std::convertible_to<std::unique_ptr<Controller>>;
};

// One --controller argument, parsed and checked before any run starts (parse_controller_spec),
// or a description an earlier report recorded (bench merge: it describes itself but makes no
// controller). A value type: copies share the source, which is never changed.
class ControllerSpec {
 public:
  ControllerSpec() = default;
  template <ControllerSource T>
  ControllerSpec(T source, std::string label, std::string text)
      : label(std::move(label)),
        text(std::move(text)),
        inner_(std::make_shared<const Holder<T>>(std::move(source))) {}
  static ControllerSpec from_record(const Json& description);

  std::string label;  // names it in the reports
  std::string text;   // as given

  std::string kind() const;
  Json describe() const;  // the source's description with label and spec
  std::unique_ptr<Controller> make(const RunContext& context) const;
  std::vector<ParamSpec> parameters() const;
  Json parameter_values() const;
  bool can_set_parameters() const;
  ControllerSpec with_parameter(const std::string& name, double value) const;
  std::string name() const;
  std::string failure(const std::string& message) const;
  void after_run(const std::filesystem::path& log) const;
  // Called after a run that finished: lets an exec: process exit cleanly, calls a py: end().
  static void finish(Controller& controller);

  // The source as its own type, or nullptr (pagmo's extract()).
  template <class T>
  const T* extract() const {
    auto* holder = dynamic_cast<const Holder<T>*>(inner_.get());
    return holder ? &holder->value : nullptr;
  }

 private:
  struct Inner {
    virtual ~Inner() = default;
    virtual std::string kind() const = 0;
    virtual Json describe() const = 0;
    virtual std::unique_ptr<Controller> make(const RunContext& context) const = 0;
    virtual std::vector<ParamSpec> parameters() const = 0;
    virtual Json parameter_values() const = 0;
    virtual bool can_set_parameters() const = 0;
    virtual std::shared_ptr<const Inner> with_parameter(const std::string& name,
                                                        double value) const = 0;
    virtual std::string name() const = 0;
    virtual bool has_name() const = 0;
    virtual std::string failure(const std::string& label, const std::string& message) const = 0;
    virtual void after_run(const std::filesystem::path& log) const = 0;
  };

  template <class T>
  struct Holder final : Inner {
    explicit Holder(T v) : value(std::move(v)) {}
    T value;
    std::string kind() const override { return value.kind(); }
    Json describe() const override { return value.describe(); }
    std::unique_ptr<Controller> make(const RunContext& context) const override {
      return value.make(context);
    }
    std::vector<ParamSpec> parameters() const override {
      if constexpr (requires { value.parameters(); }) return value.parameters();
      return {};
    }
    Json parameter_values() const override {
      if constexpr (requires { value.parameter_values(); }) return value.parameter_values();
      return Json::object();
    }
    bool can_set_parameters() const override {
      return requires {
        value.with_parameter(std::string(), 0.0);
      };
    }
    std::shared_ptr<const Inner> with_parameter(const std::string& name, double v) const override {
      if constexpr (requires { value.with_parameter(name, v); }) {
        return std::make_shared<const Holder<T>>(value.with_parameter(name, v));
      }
      throw Error(value.kind() + ": controllers of this kind take no parameters");
    }
    std::string name() const override {
      if constexpr (requires { value.name(); }) return value.name();
      return {};
    }
    bool has_name() const override {
      return requires {
        value.name();
      };
    }
    std::string failure(const std::string& label, const std::string& message) const override {
      if constexpr (requires { value.failure(label, message); })
        return value.failure(label, message);
      return message;
    }
    void after_run(const std::filesystem::path& log) const override {
      if constexpr (requires { value.after_run(log); }) value.after_run(log);
    }
  };

  const Inner& inner() const;
  std::shared_ptr<const Inner> inner_;
  Json recorded_;
};

//   NAME[:PRESET][:PARAMS.json]   a built-in (autogdm bench --list)
//   lib:PATH.so[:PARAMS.json]     a plug-in library (controller_abi.h)
//   exec:COMMAND                  a process speaking the line-JSON protocol
//   py:FILE.py[:CLASS][:PARAMS.json]  a Python class run in-process (docs/python.md)
// optionally prefixed with LABEL= to name it in the reports.
// `context` (bench's limits and isolation choices) decides how py: specs are loaded: in this
// process (none given, or py_in_host false) or by a confined autogdm.controller_host.
ControllerSpec parse_controller_spec(const std::string& text, const RunContext* context = nullptr);

}  // namespace autogdm
