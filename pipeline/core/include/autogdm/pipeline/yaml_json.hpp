#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// Reads a YAML file of one document whose maps hold each key once (yaml-cpp keeps the last of
// repeated keys and reads only the first document, silently); throws naming the file and line.
// An empty file is a null node.
YAML::Node load_yaml_file(const std::filesystem::path& path);

// YAML config files as JSON: maps, sequences, scalars as strings (a stage or option parses its
// own types). A file whose top is not a map (or empty: {}) is refused; throws naming the file.
Json yaml_file_to_json(const std::filesystem::path& path);
// JSON (maps, arrays, scalars) as YAML text, for config files other tools read back.
std::string json_to_yaml(const Json& j);

}  // namespace autogdm
