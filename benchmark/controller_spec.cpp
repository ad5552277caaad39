#include "controller_spec.hpp"

#include <regex>

#include "controllers/builtin.hpp"
#include "plugins/exec_controller.hpp"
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

// A process that wrote nothing to stderr leaves no empty log behind.
void remove_if_empty(const fs::path& log) {
  std::error_code ec;
  if (fs::exists(log) && fs::file_size(log, ec) == 0) fs::remove(log, ec);
}

// The four kinds autogdm knows, one ControllerSource each.

struct BuiltinSource {
  const BuiltinController* builtin = nullptr;
  Params params;  // resolved values

  std::string kind() const { return "builtin"; }
  std::string name() const { return builtin->name; }
  Json describe() const {
    return {{"kind", "builtin"},
            {"parameters", params.to_json()},
            {"source", builtin->source},
            {"tuned_on", builtin->tuned_on}};
  }
  std::unique_ptr<Controller> make(const RunContext&) const { return builtin->make(params); }
  std::vector<ParamSpec> parameters() const { return builtin->params; }
  Json parameter_values() const { return params.to_json(); }
  BuiltinSource with_parameter(const std::string& name, double value) const {
    BuiltinSource s = *this;
    s.params.set(name, value);
    return s;
  }
};

struct LibSource {
  std::shared_ptr<const PluginLibrary> library;
  Json params_json = Json::object();  // what PARAMS.json held
  std::vector<ParamSpec> specs;       // its parameters_json, checked when parsed

  std::string kind() const { return "lib"; }
  Json describe() const {
    return {{"kind", "lib"},
            {"library", fs::absolute(library->path()).string()},
            {"name", library->name()},
            {"parameters", params_json}};
  }
  std::unique_ptr<Controller> make(const RunContext& context) const {
    if (context.lib_in_process)
      return std::make_unique<InProcessLibController>(library, params_json.dump());
    return std::make_unique<LibController>(library, params_json.dump(), context.log,
                                           context.step_timeout, context.run_timeout,
                                           context.start_timeout, context.limits);
  }
  std::vector<ParamSpec> parameters() const { return specs; }
  Json parameter_values() const { return params_json; }
  LibSource with_parameter(const std::string& name, double value) const {
    LibSource s = *this;
    s.params_json[name] = value;
    return s;
  }
  // The host's messages do not name the plug-in.
  std::string failure(const std::string& label, const std::string& message) const {
    return label + ": " + message;
  }
};

struct ExecSource {
  std::string command;

  std::string kind() const { return "exec"; }
  Json describe() const { return {{"kind", "exec"}, {"command", command}}; }
  std::unique_ptr<Controller> make(const RunContext& context) const {
    return std::make_unique<ExecController>(command, Json::object(), context.log,
                                            ExecLimits{context.start_timeout, context.step_timeout,
                                                       context.run_timeout, context.limits});
  }
  void after_run(const fs::path& log) const { remove_if_empty(log); }
};

struct PythonSource {
  std::shared_ptr<const PythonControllerSource> python;
  Json params_json = Json::object();

  std::string kind() const { return "python"; }
  Json describe() const {
    return {{"kind", "python"},
            {"file", fs::absolute(python->file()).string()},
            {"class", python->class_name()},
            {"parameters", values_with_defaults()}};
  }
  std::unique_ptr<Controller> make(const RunContext& context) const {
    return python->make(params_json.dump(), context.log);
  }
  std::vector<ParamSpec> parameters() const { return python->parameters(); }
  Json parameter_values() const { return params_json; }
  // The declared defaults overlaid with PARAMS.json.
  Json values_with_defaults() const {
    Json values = Json::object();
    for (const ParamSpec& p : python->parameters()) values[p.name] = p.default_value;
    for (auto& [k, v] : params_json.items()) values[k] = v;
    return values;
  }
  PythonSource with_parameter(const std::string& name, double value) const {
    PythonSource s = *this;
    s.params_json[name] = value;
    return s;
  }
};

// py: with --py-isolation host: the class runs in `python3 -m autogdm.controller_host FILE CLASS`,
// an exec: program under the plug-in confinement; its parameters are read by the same module,
// confined too, when the spec is parsed.
struct HostedPythonSource {
  std::string file, class_name, command;
  std::vector<ParamSpec> specs;
  Json params_json = Json::object();

  std::string kind() const { return "python"; }
  Json describe() const {
    return {{"kind", "python"},
            {"file", file},
            {"class", class_name},
            {"isolation", "host"},
            {"parameters", values_with_defaults()}};
  }
  std::unique_ptr<Controller> make(const RunContext& context) const {
    return std::make_unique<ExecController>(command, values_with_defaults(), context.log,
                                            ExecLimits{context.start_timeout, context.step_timeout,
                                                       context.run_timeout, context.limits});
  }
  std::vector<ParamSpec> parameters() const { return specs; }
  Json parameter_values() const { return params_json; }
  Json values_with_defaults() const {
    Json values = Json::object();
    for (const ParamSpec& p : specs) values[p.name] = p.default_value;
    for (auto& [k, v] : params_json.items()) values[k] = v;
    return values;
  }
  HostedPythonSource with_parameter(const std::string& name, double value) const {
    HostedPythonSource s = *this;
    s.params_json[name] = value;
    return s;
  }
  void after_run(const fs::path& log) const { remove_if_empty(log); }
};

// A word for /bin/sh -c, quoted.
std::string shell_quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out.append("'\\''");
    else
      out.push_back(c);
  }
  out.push_back('\'');
  return out;
}

#ifndef AUTOGDM_PYTHON_EXECUTABLE
#define AUTOGDM_PYTHON_EXECUTABLE "python3"
#endif

// The folder holding the `autogdm` package a hosted py: class imports: this build's, when the
// running tool is this build's, else the installed one (python3 finds it itself).
std::string python_package_dir() {
  if (const char* given = std::getenv("AUTOGDM_PYTHON_PACKAGE"); given && *given) return given;
#ifdef AUTOGDM_PYTHON_PACKAGE_BUILD
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  fs::path build = AUTOGDM_PYTHON_PACKAGE_BUILD;
  if (!ec && fs::exists(build / "autogdm" / "controller_host.py") &&
      self.parent_path().parent_path() == build.parent_path())
    return build.string();
#endif
  return {};
}

HostedPythonSource hosted_python(const std::string& given, const std::string& file,
                                 const std::string& class_name, const RunContext& context) {
  if (!fs::exists(file)) throw Error("--controller " + given + ": " + file + ": no such file");
  HostedPythonSource source;
  source.file = fs::absolute(file).lexically_normal().string();
  std::string package = python_package_dir();
  std::string prefix = package.empty() ? "" : "PYTHONPATH=" + shell_quoted(package) + " ";
  auto command = [&](const std::string& mode, const std::string& cls) {
    std::string line = prefix;
    line.append(shell_quoted(AUTOGDM_PYTHON_EXECUTABLE)).append(" -m autogdm.controller_host ");
    line.append(mode);
    line.append(shell_quoted(source.file));
    if (!cls.empty()) line.append(" ").append(shell_quoted(cls));
    return line;
  };
  std::string text;
  try {
    text = run_confined(command("--describe ", class_name), context.limits, context.start_timeout);
  } catch (const Error& e) {
    throw Error("--controller " + given +
                ": reading the class (confined, --py-isolation host): " + e.what());
  }
  Json d;
  try {
    d = Json::parse(text);
  } catch (const Json::exception&) {
    throw Error("--controller " + given + ": autogdm.controller_host --describe printed '" +
                text.substr(0, 80) + "', not JSON");
  }
  source.class_name = d.value("class", class_name);
  const Json& list = d.contains("parameters") ? d["parameters"] : Json::array();
  source.specs = param_specs_from_json(list, file + ": " + source.class_name + ".parameters");
  for (const ParamSpec& p : source.specs)
    if (p.default_value < p.min || p.default_value > p.max)
      throw Error(file + ": " + source.class_name + ".parameters: " + p.name +
                  ": the default must lie in [min, max]");
  source.command = command("", source.class_name);
  return source;
}

ControllerSpec parse_exec(const std::string& given, std::string label, const std::string& text) {
  ExecSource source;
  source.command = text.substr(5);
  std::string& command = source.command;
  if (command.size() >= 2 && command.front() == '"' && command.back() == '"')
    command = command.substr(1, command.size() - 2);
  if (command.find_first_not_of(' ') == std::string::npos)
    throw Error("--controller " + given + ": exec: needs a command");
  if (label.empty()) {
    // The script's file name, the most telling word of a command line.
    std::string word, best;
    for (char c : command + " ") {
      if (c == ' ') {
        if (word.find('.') != std::string::npos || word.find('/') != std::string::npos) best = word;
        word.clear();
      } else {
        word += c;
      }
    }
    if (best.empty()) best = command.substr(0, command.find(' '));
    label = "exec:" + fs::path(best).filename().string();
  }
  return ControllerSpec(std::move(source), std::move(label), given);
}

// py:FILE.py[:CLASS][:PARAMS.json]
ControllerSpec parse_python(const std::string& given, std::string label, const std::string& text,
                            const RunContext* context) {
  PythonSource source;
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
    extra.push_back(rest.substr(start + 1, colon == std::string::npos ? colon : colon - start - 1));
    start = colon == std::string::npos ? rest.size() : colon;
  }
  for (const std::string& part : extra) {
    if (ends_with(part, ".json"))
      source.params_json = read_params(part);
    else if (class_name.empty() && !part.empty())
      class_name = part;
    else
      throw Error("--controller " + given + ": '" + part +
                  "' is neither a class name nor a parameter file (.json)");
  }
  if (label.empty()) label = "py:" + fs::path(file).stem().string();
  if (context && context->py_in_host) {
    HostedPythonSource hosted = hosted_python(given, file, class_name, *context);
    hosted.params_json = source.params_json;
    return ControllerSpec(std::move(hosted), std::move(label), given);
  }
  source.python = load_python_controller(given, file, class_name);
  return ControllerSpec(std::move(source), std::move(label), given);
}

ControllerSpec parse_lib(const std::string& given, std::string label, const std::string& text) {
  LibSource source;
  std::string rest = text.substr(4);
  size_t colon = rest.rfind(':');
  fs::path library = rest;
  if (colon != std::string::npos && ends_with(rest, ".json")) {
    library = rest.substr(0, colon);
    source.params_json = read_params(rest.substr(colon + 1));
  }
  source.library = std::make_shared<PluginLibrary>(library);
  source.specs = source.library->parameters();
  if (label.empty()) label = "lib:" + library.stem().string();
  return ControllerSpec(std::move(source), std::move(label), given);
}

// NAME[:PRESET][:PARAMS.json]
ControllerSpec parse_builtin(const std::string& given, std::string label, const std::string& text) {
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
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
  BuiltinSource source{builtin, Params(builtin->params)};
  for (size_t k = 1; k < parts.size(); ++k) {
    const std::string& part = parts[k];
    if (ends_with(part, ".json")) {
      source.params.apply_json(read_params(part), part);
    } else if (builtin->presets.count(part)) {
      for (const auto& [name, value] : builtin->presets.at(part)) source.params.set(name, value);
    } else {
      std::string known;
      for (const auto& [name, values] : builtin->presets)
        known += (known.empty() ? "" : ", ") + name;
      throw Error("--controller " + given + ": '" + part +
                  "' is neither a parameter file (.json) nor a preset of " + builtin->name +
                  (known.empty() ? " (it has none)" : " (" + known + ")"));
    }
  }
  if (label.empty()) {
    label = builtin->name;
    for (size_t k = 1; k < parts.size(); ++k) {
      label += ':';
      label += ends_with(parts[k], ".json") ? fs::path(parts[k]).stem().string() : parts[k];
    }
  }
  return ControllerSpec(std::move(source), std::move(label), given);
}

}  // namespace

ControllerSpec parse_controller_spec(const std::string& given, const RunContext* context) {
  std::string text = given, label;
  static const std::regex labelled("^([A-Za-z0-9_.+-]+)=(.+)$");
  std::smatch m;
  if (text.rfind("lib:", 0) != 0 && text.rfind("exec:", 0) != 0 && text.rfind("py:", 0) != 0 &&
      std::regex_match(text, m, labelled)) {
    label = m[1];
    text = m[2];
  }
  if (text.rfind("exec:", 0) == 0) return parse_exec(given, label, text);
  if (text.rfind("py:", 0) == 0) return parse_python(given, label, text, context);
  if (text.rfind("lib:", 0) == 0) return parse_lib(given, label, text);
  return parse_builtin(given, label, text);
}

ControllerSpec ControllerSpec::from_record(const Json& description) {
  ControllerSpec spec;
  spec.recorded_ = description;
  spec.label = description.at("label").get<std::string>();
  spec.text = description.value("spec", std::string());
  return spec;
}

const ControllerSpec::Inner& ControllerSpec::inner() const {
  if (!inner_) {
    throw Error("controller " + label +
                " is known only from an earlier report's record: it cannot be run again here");
  }
  return *inner_;
}

std::string ControllerSpec::kind() const {
  return inner_ ? inner_->kind() : recorded_.value("kind", std::string());
}

Json ControllerSpec::describe() const {
  if (!inner_) return recorded_;
  Json j = inner_->describe();
  j["label"] = label;
  j["spec"] = text;
  return j;
}

std::unique_ptr<Controller> ControllerSpec::make(const RunContext& context) const {
  return inner().make(context);
}
std::vector<ParamSpec> ControllerSpec::parameters() const {
  return inner().parameters();
}
Json ControllerSpec::parameter_values() const {
  return inner().parameter_values();
}
bool ControllerSpec::can_set_parameters() const {
  return inner().can_set_parameters();
}

ControllerSpec ControllerSpec::with_parameter(const std::string& name, double value) const {
  ControllerSpec s = *this;
  s.inner_ = inner().with_parameter(name, value);
  return s;
}

std::string ControllerSpec::name() const {
  return inner().has_name() ? inner().name() : text;
}

std::string ControllerSpec::failure(const std::string& message) const {
  return inner().failure(label, message);
}

void ControllerSpec::after_run(const fs::path& log) const {
  inner().after_run(log);
}

void ControllerSpec::finish(Controller& controller) {
  controller.end();
}

}  // namespace autogdm
