#include "builtin.hpp"

namespace autogdm {

const std::vector<BuiltinController>& builtin_controllers() {
  static const std::vector<BuiltinController> all = {
      sniffy_bug_controller(), sniffy_bug_prose_controller(), pso_controller(),
      ecoli_controller(),      random_walker_controller(),    dung_beetle_controller(),
      surge_cast_controller(), gradient_controller(),         surge_map_controller()};
  return all;
}

const BuiltinController* find_builtin(const std::string& name) {
  for (const BuiltinController& c : builtin_controllers())
    if (c.name == name) return &c;
  return nullptr;
}

}  // namespace autogdm
