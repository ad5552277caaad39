#include "autogdm/pipeline/yaml_json.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <map>
#include <vector>

#include "autogdm/formats/atomic_file.hpp"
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

// A config file's values, aliases expanded, may number at most this many: a kilobyte of nested
// aliases ("billion laughs") expands to billions, and every walk over it would hang.
constexpr long kMostNodes = 200000;

// And nest at most this deep: an alias inside its own anchor (a0: &a0 [*a0]) makes a cycle that
// yaml-cpp hands over as such, and every walk over it recursed until the stack ran out (the
// fuzzer found it).
constexpr int kDeepest = 64;

void check_unique_keys(const YAML::Node& node, const std::filesystem::path& path, long& budget,
                       int depth = 0) {
  if (--budget < 0)
    throw Error(path.string() + ": expands to more than " + std::to_string(kMostNodes) +
                " values (aliases, *name, repeating parts of the file); a config file is refused "
                "past that");
  if (depth > kDeepest)
    throw Error(path.string() + ":" + std::to_string(node.Mark().line + 1) +
                ": nests deeper than " + std::to_string(kDeepest) +
                " levels (an alias inside its own anchor, *name within &name, loops forever); a "
                "config file is refused past that");
  if (node.IsMap()) {
    std::map<std::string, int> first_line;
    for (const auto& item : node) {
      int line = item.first.Mark().line + 1;
      if (item.first.IsScalar()) {
        auto [it, fresh] = first_line.emplace(item.first.Scalar(), line);
        if (!fresh) {
          throw Error(path.string() + ":" + std::to_string(line) + ": key '" + item.first.Scalar() +
                      "' appears twice in one map (first at line " + std::to_string(it->second) +
                      "); say it once");
        }
      }
      check_unique_keys(item.second, path, budget, depth + 1);
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) check_unique_keys(item, path, budget, depth + 1);
  }
}

}  // namespace

YAML::Node load_yaml_file(const std::filesystem::path& path) {
  require_regular_file(path, 16ULL << 20);  // a config file is text of at most 16 MiB
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::ParserException& e) {
    throw Error(path.string() + ":" + std::to_string(e.mark.line + 1) +
                ": not valid YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(path.string() + ": cannot read YAML file: " + e.what());
  }
  // A second document ("---" or "..." at the start of a line after some content) would be
  // ignored by LoadFile. (YAML::LoadAllFromFile finds them, but loops forever on some damaged
  // files: the fuzzer found one.)
  std::ifstream in(path);
  std::string line;
  bool content = false;  // the current document has content
  int documents = 0;     // documents with content
  while (std::getline(in, line)) {
    bool marker = (line.rfind("---", 0) == 0 || line.rfind("...", 0) == 0) &&
                  (line.size() == 3 || line[3] == ' ' || line[3] == '\t' || line[3] == '\r');
    if (marker) {
      content = false;
      continue;
    }
    size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos && line[first] != '#' && !content) {
      content = true;
      ++documents;
    }
  }
  if (documents > 1) {
    throw Error(path.string() + ": holds " + std::to_string(documents) +
                " YAML documents (separated by ---); a config file is one");
  }
  long budget = kMostNodes;
  check_unique_keys(root, path, budget);
  return root;
}

Json yaml_file_to_json(const std::filesystem::path& path) {
  try {
    YAML::Node root = load_yaml_file(path);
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
