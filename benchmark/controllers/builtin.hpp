#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../controller.hpp"
#include "params.hpp"

namespace autogdm {

// A controller that ships with autogdm: its parameters with their ranges (for autogdm evolve),
// named parameter sets, and a factory.
struct BuiltinController {
  std::string name;
  std::string summary;
  std::string source;  // the publication it follows
  // What its parameters and design were tuned on, so a score on those environments is read as
  // in-sample (docs/benchmark.md, "Held-out evaluation").
  std::string tuned_on = "nothing here: its publication's parameters";
  std::vector<ParamSpec> params;
  std::map<std::string, std::map<std::string, double>> presets;
  std::function<std::unique_ptr<Controller>(const Params&)> make;
};

const std::vector<BuiltinController>& builtin_controllers();
const BuiltinController* find_builtin(const std::string& name);

// One per file in controllers/.
BuiltinController sniffy_bug_controller();
BuiltinController sniffy_bug_prose_controller();
BuiltinController pso_controller();
BuiltinController ecoli_controller();
BuiltinController random_walker_controller();
BuiltinController dung_beetle_controller();
BuiltinController surge_cast_controller();
BuiltinController gradient_controller();
BuiltinController surge_map_controller();
// surge_s, cast_leg_s, cast_legs, threshold: the moth programme's parameters (SurgeCastProgramme).
std::vector<ParamSpec> surge_cast_programme_params();

}  // namespace autogdm
