#include "autogdm/pipeline/yaml_json.hpp"

#include <yaml-cpp/yaml.h>

#include "autogdm/formats/error.hpp"

namespace autogdm {
namespace {

Json to_json(const YAML::Node& node) {
  if (node.IsMap()) {
    Json j = Json::object();
    for (const auto& item : node) j[item.first.as<std::string>()] = to_json(item.second);
    return j;
  }
  if (node.IsSequence()) {
    Json j = Json::array();
    for (const auto& item : node) j.push_back(to_json(item));
    return j;
  }
  if (node.IsScalar()) return node.Scalar();
  return nullptr;
}

void emit(YAML::Emitter& out, const Json& j) {
  if (j.is_object()) {
    out << YAML::BeginMap;
    for (const auto& [key, value] : j.items()) {
      out << YAML::Key << key << YAML::Value;
      emit(out, value);
    }
    out << YAML::EndMap;
  } else if (j.is_array()) {
    out << YAML::BeginSeq;
    for (const Json& item : j) emit(out, item);
    out << YAML::EndSeq;
  } else if (j.is_string()) {
    out << j.get<std::string>();
  } else if (j.is_null()) {
    out << YAML::Null;
  } else {
    out << j.dump();
  }
}

}  // namespace

Json yaml_file_to_json(const std::filesystem::path& path) {
  try {
    YAML::Node root = YAML::LoadFile(path.string());
    if (!root.IsNull() && !root.IsMap()) throw Error(path.string() + ": the file must be a map");
    return root.IsNull() ? Json::object() : to_json(root);
  } catch (const YAML::Exception& e) {
    throw Error(path.string() + ": not valid YAML: " + e.what());
  }
}

std::string json_to_yaml(const Json& j) {
  YAML::Emitter out;
  emit(out, j);
  return out.c_str();
}

}  // namespace autogdm
