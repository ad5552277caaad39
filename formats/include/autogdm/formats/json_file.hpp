#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

namespace autogdm {

using Json = nlohmann::json;

Json read_json_file(const std::filesystem::path& path);
// Sorted keys, two-space indent, trailing newline, atomic: the same content gives the same bytes.
void write_json_file(const std::filesystem::path& path, const Json& value);

}  // namespace autogdm
