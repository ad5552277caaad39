#include "controller_spec.hpp"

#include <regex>

#include "controllers/builtin.hpp"
#include "plugins/lib_controller.hpp"
#include "plugins/python_source.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A parameter file: {"name": value, ...}, or autogdm evolve's output whose "parameters" holds them.
Json read_params(const fs::path& path) {
  Json j = read_json_file(path);
  if (j.is_object() && j.contains("parameters") && j["parameters"].is_object())
    return j["parameters"];
  return j;
}

}  // namespace

ControllerSpec parse_controller_spec(const std::string& given) {
  ControllerSpec spec;
  spec.text = given;
  std::string text = given;
  static const std::regex labelled("^([A-Za-z0-9_.+-]+)=(.+)$");
  std::smatch m;
  if (text.rfind("lib:", 0) != 0 && text.rfind("exec:", 0) != 0 && text.rfind("py:", 0) != 0 &&
      std::regex_match(text, m, labelled)) {
    spec.label = m[1];
    text = m[2];
  }
  if (text.rfind("exec:", 0) == 0) {
    spec.kind = ControllerSpec::Kind::kExec;
    spec.command = text.substr(5);
    if (spec.command.size() >= 2 && spec.command.front() == '"' && spec.command.back() == '"')
      spec.command = spec.command.substr(1, spec.command.size() - 2);
    if (spec.command.find_first_not_of(' ') == std::string::npos)
      throw Error("--controller " + given + ": exec: needs a command");
    if (spec.label.empty()) {
      // The script's file name, the most telling word of a command line.
      std::string word, best;
      for (char c : spec.command + " ") {
        if (c == ' ') {
          if (word.find('.') != std::string::npos || word.find('/') != std::string::npos)
            best = word;
          word.clear();
        } else {
          word += c;
        }
      }
      if (best.empty()) best = spec.command.substr(0, spec.command.find(' '));
      spec.label = "exec:" + fs::path(best).filename().string();
    }
    return spec;
  }
  if (text.rfind("py:", 0) == 0) {
    // py:FILE.py[:CLASS][:PARAMS.json]
    spec.kind = ControllerSpec::Kind::kPython;
    std::string rest = text.substr(3);
    size_t end = rest.find(".py");
    while (end != std::string::npos && end + 3 < rest.size() && rest[end + 3] != ':')
      end = rest.find(".py", end + 1);
    if (end == std::string::npos)
      throw Error("--controller " + given +
                  ": py: needs a Python file, py:FILE.py[:CLASS][:PARAMS.json]");
    std::string file = rest.substr(0, end + 3), class_name;
    std::vector<std::string> extra;
    for (size_t start = end + 3; start < rest.size();) {
      size_t colon = rest.find(':', start + 1);
      extra.push_back(
          rest.substr(start + 1, colon == std::string::npos ? colon : colon - start - 1));
      start = colon == std::string::npos ? rest.size() : colon;
    }
    for (const std::string& part : extra) {
      if (ends_with(part, ".json"))
        spec.params_json = read_params(part);
      else if (class_name.empty() && !part.empty())
        class_name = part;
      else
        throw Error("--controller " + given + ": '" + part +
                    "' is neither a class name nor a parameter file (.json)");
    }
    spec.python = load_python_controller(given, file, class_name);
    spec.param_specs = spec.python->parameters();
    if (spec.label.empty()) spec.label = "py:" + fs::path(file).stem().string();
    return spec;
  }
  if (text.rfind("lib:", 0) == 0) {
    spec.kind = ControllerSpec::Kind::kLib;
    std::string rest = text.substr(4);
    size_t colon = rest.rfind(':');
    fs::path library = rest;
    if (colon != std::string::npos && ends_with(rest, ".json")) {
      library = rest.substr(0, colon);
      spec.params_json = read_params(rest.substr(colon + 1));
    }
    spec.library = std::make_shared<PluginLibrary>(library);
    spec.param_specs = spec.library->parameters();
    if (spec.label.empty()) spec.label = "lib:" + library.stem().string();
    return spec;
  }
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    size_t colon = text.find(':', start);
    parts.push_back(text.substr(start, colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  const BuiltinController* builtin = find_builtin(parts[0]);
  if (!builtin) {
    std::string known;
    for (const BuiltinController& c : builtin_controllers())
      known += (known.empty() ? "" : ", ") + c.name;
    throw Error("--controller " + given + ": '" + parts[0] + "' is not a built-in controller (" +
                known + "), nor lib:PATH.so, exec:COMMAND or py:FILE.py");
  }
  spec.kind = ControllerSpec::Kind::kBuiltin;
  spec.builtin = builtin->name;
  spec.param_specs = builtin->params;
  spec.params = Params(builtin->params);
  for (size_t k = 1; k < parts.size(); ++k) {
    const std::string& part = parts[k];
    if (ends_with(part, ".json")) {
      spec.params.apply_json(read_params(part), part);
    } else if (builtin->presets.count(part)) {
      for (const auto& [name, value] : builtin->presets.at(part)) spec.params.set(name, value);
    } else {
      std::string known;
      for (const auto& [name, values] : builtin->presets)
        known += (known.empty() ? "" : ", ") + name;
      throw Error("--controller " + given + ": '" + part +
                  "' is neither a parameter file (.json) nor a preset of " + builtin->name +
                  (known.empty() ? " (it has none)" : " (" + known + ")"));
    }
  }
  if (spec.label.empty()) {
    spec.label = builtin->name;
    for (size_t k = 1; k < parts.size(); ++k) {
      spec.label += ':';
      spec.label += ends_with(parts[k], ".json") ? fs::path(parts[k]).stem().string() : parts[k];
    }
  }
  return spec;
}

Json ControllerSpec::describe() const {
  if (!recorded.is_null()) return recorded;
  Json j = {{"label", label}, {"spec", text}};
  switch (kind) {
    case Kind::kBuiltin: {
      j["kind"] = "builtin";
      j["parameters"] = params.to_json();
      const BuiltinController* b = find_builtin(builtin);
      j["source"] = b->source;
      break;
    }
    case Kind::kLib:
      j["kind"] = "lib";
      j["library"] = fs::absolute(library->path()).string();
      j["name"] = library->name();
      j["parameters"] = params_json;
      break;
    case Kind::kExec:
      j["kind"] = "exec";
      j["command"] = command;
      break;
    case Kind::kPython: {
      j["kind"] = "python";
      j["file"] = fs::absolute(python->file()).string();
      j["class"] = python->class_name();
      Json values = Json::object();
      for (const ParamSpec& p : param_specs) values[p.name] = p.default_value;
      for (auto& [k, v] : params_json.items()) values[k] = v;
      j["parameters"] = values;
      break;
    }
  }
  return j;
}

std::unique_ptr<Controller> ControllerSpec::make(const RunContext& context) const {
  switch (kind) {
    case Kind::kBuiltin:
      return find_builtin(builtin)->make(params);
    case Kind::kLib:
      if (context.lib_in_process)
        return std::make_unique<InProcessLibController>(library, params_json.dump());
      return std::make_unique<LibController>(library, params_json.dump(), context.log,
                                             context.step_timeout, context.run_timeout,
                                             context.start_timeout, context.limits);
    case Kind::kExec:
      return std::make_unique<ExecController>(
          command, params_json, context.log,
          ExecLimits{context.start_timeout, context.step_timeout, context.run_timeout,
                     context.limits});
    case Kind::kPython:
      return python->make(params_json.dump(), context.log);
  }
  return nullptr;
}

void ControllerSpec::finish(Controller& controller) {
  controller.end();
}

}  // namespace autogdm
