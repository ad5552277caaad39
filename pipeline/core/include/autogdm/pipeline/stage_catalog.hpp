#pragma once

#include <string>
#include <vector>

namespace autogdm {

// Every command of autogdm in one list: the pipeline stages in pipeline order, then the other
// commands. It gives the order `autogdm run` follows and the fingerprints use, the sections a
// config file may hold, and `autogdm --help`. A new stage adds one entry here and its Stage to
// front/stage_registry.cpp, which checks at start-up that the two agree.
struct CommandEntry {
  std::string name;
  bool pipeline_stage = false;  // run by `autogdm run`, recorded in env.json "stages"
  bool config_section = false;  // a config file may hold a section of its options
  std::string summary;          // for --help; a pipeline stage's comes from its Stage
};

const std::vector<CommandEntry>& command_catalog();
// The pipeline stages' names, in order.
const std::vector<std::string>& pipeline_stage_names();
// True when a config file may hold a section named NAME.
bool is_config_section(const std::string& name);

}  // namespace autogdm
