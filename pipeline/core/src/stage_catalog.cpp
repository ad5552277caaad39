#include "autogdm/pipeline/stage_catalog.hpp"

#include <algorithm>

namespace autogdm {

const std::vector<CommandEntry>& command_catalog() {
  static const std::vector<CommandEntry> entries = {
      {"envgen", true, true, ""},
      {"stl", true, true, ""},
      {"case", true, true, ""},
      {"solve", true, true, ""},
      {"disperse", true, true, ""},
      {"run", false, false, "run every stage on a folder, skipping those up to date"},
      {"bench", false, true, "score gas-source-localization controllers on gas tensors"},
      {"evolve", false, true, "evolve a controller's parameters on a dataset (pagmo2)"},
      {"dataset", false, true, "build, verify and publish environment sets (local or Slurm)"},
      {"import", false, false,
       "environment folders from other tools (swarmulator: the Sniffy Bug paper's simulator)"},
      {"inspect", false, false, "what a gas.h5 or wind.h5 holds, checksums, values at a point"},
      {"render", false, false, "pictures (and video) of gas and wind files"},
  };
  return entries;
}

const std::vector<std::string>& pipeline_stage_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const CommandEntry& e : command_catalog())
      if (e.pipeline_stage) out.push_back(e.name);
    return out;
  }();
  return names;
}

bool is_config_section(const std::string& name) {
  const auto& all = command_catalog();
  return std::any_of(all.begin(), all.end(),
                     [&](const CommandEntry& e) { return e.config_section && e.name == name; });
}

}  // namespace autogdm
