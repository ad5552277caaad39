#include "autogdm/pipeline/option_set.hpp"

#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/stage_catalog.hpp"
#include "autogdm/pipeline/version.hpp"
#include "autogdm/pipeline/yaml_json.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

std::string dashed(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

std::string underscored(std::string name) {
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string bound_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char text[32];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(text, sizeof text, "%.0f", v);
  } else {
    std::snprintf(text, sizeof text, "%.6g", v);
  }
  return text;
}

// The numbers a value holds (none for strings and flags).
std::vector<double> numbers_of(const OptionValue& value) {
  if (const auto* v = std::get_if<long long>(&value)) return {double(*v)};
  if (const auto* v = std::get_if<double>(&value)) return {*v};
  if (const auto* v = std::get_if<IntRange>(&value)) return {double(v->min), double(v->max)};
  if (const auto* v = std::get_if<DoubleRange>(&value)) return {v->min, v->max};
  if (const auto* v = std::get_if<Size2>(&value)) return {v->x, v->y};
  return {};
}

bool is_numeric(const OptionValue& value) {
  return !std::holds_alternative<bool>(value) && !std::holds_alternative<std::string>(value) &&
         !std::holds_alternative<StringList>(value);
}

}  // namespace

Bounds Bounds::any() {
  Bounds b;
  b.declared = true;
  return b;
}
Bounds Bounds::at_least(double v) {
  Bounds b = any();
  b.min = v;
  return b;
}
Bounds Bounds::above(double v) {
  Bounds b = at_least(v);
  b.min_open = true;
  return b;
}
Bounds Bounds::at_most(double v) const {
  Bounds b = *this;
  b.declared = true;
  b.max = v;
  b.max_open = false;
  return b;
}
Bounds Bounds::below(double v) const {
  Bounds b = at_most(v);
  b.max_open = true;
  return b;
}
Bounds Bounds::or_value(double v) const {
  Bounds b = *this;
  b.special = v;
  return b;
}

bool Bounds::contains(double v) const {
  if (special && v == *special) return true;
  bool low = min_open ? v > min : v >= min;
  bool high = max_open ? v < max : v <= max;
  return low && high;  // false for NaN
}

std::string Bounds::text() const {
  std::string out;
  bool has_min = !std::isinf(min), has_max = !std::isinf(max);
  if (has_min && has_max && !min_open && !max_open) {
    out = bound_number(min) + " to " + bound_number(max);
  } else {
    if (has_min) out = (min_open ? "> " : ">= ") + bound_number(min);
    if (has_max)
      out += (has_min ? " and " : "") + std::string(max_open ? "< " : "<= ") + bound_number(max);
    if (out.empty()) out = "any finite number";
  }
  if (special) out = bound_number(*special) + ", or " + out;
  return out;
}

void OptionSet::declare(OptionSpec spec, Bounds bounds) {
  std::string name = spec.name;
  OptionValue value = spec.default_value;
  if (is_numeric(value)) {
    if (!bounds.declared) {
      throw Error("internal: numeric option " + name + " of " + stage_ +
                  " declares no bounds (Bounds::any() if every finite value is valid)");
    }
    for (double v : numbers_of(value)) {
      if (!bounds.contains(v)) {
        throw Error("internal: the default of option " + name + " of " + stage_ +
                    " is outside its bounds " + bounds.text());
      }
    }
  }
  order_.push_back(name);
  entries_[name] = Entry{std::move(spec), bounds, std::move(value), OptionSource::kDefault};
}

const OptionSet::Entry& OptionSet::entry(const std::string& name) const {
  auto it = entries_.find(name);
  if (it == entries_.end()) throw Error("internal: stage " + stage_ + " has no option " + name);
  return it->second;
}

void OptionSet::set(const std::string& name, OptionValue value, OptionSource source,
                    const std::string& what) {
  auto it = entries_.find(name);
  if (it == entries_.end()) throw Error("internal: stage " + stage_ + " has no option " + name);
  if (value.index() != it->second.value.index()) {
    throw Error("option " + name + " of " + stage_ + " must be a " +
                option_type_name(it->second.value));
  }
  const Bounds& bounds = it->second.bounds;
  for (double v : numbers_of(value)) {
    if (std::isfinite(v) && (!bounds.declared || bounds.contains(v))) continue;
    std::string shown = option_to_text(value);
    throw Error((what.empty() ? "--" + dashed(name) : what) + " " +
                (shown.empty() ? bound_number(v) : shown) + " is out of range: allowed is " +
                (bounds.declared ? bounds.text() : std::string("a finite number")) + " (" +
                it->second.spec.help + ")");
  }
  it->second.value = std::move(value);
  it->second.source = source;
}

void OptionSet::set_text(const std::string& name, const std::string& text, OptionSource source) {
  set(name, parse_option_text(text, entry(name).value, "--" + dashed(name)), source);
}

void OptionSet::set_preset_default(const std::string& name, OptionValue value) {
  if (source(name) == OptionSource::kDefault) set(name, std::move(value), OptionSource::kPreset);
}

std::string OptionSet::suggest(const std::string& unknown) const {
  std::string best;
  size_t best_distance = 3;
  for (const auto& [name, e] : entries_) {
    size_t d = edit_distance(unknown, name);
    if (d < best_distance) {
      best_distance = d;
      best = name;
    }
  }
  return best.empty() ? std::string() : " (did you mean '" + best + "'?)";
}

bool OptionSet::parse_command_line(int argc, const char* const* argv,
                                   const std::string& description) {
  CLI::App app(description, fs::path(argv[0]).filename().string());
  app.set_version_flag("--version", std::string("autogdm ") + kAutogdmVersion);
  app.get_formatter()->column_width(34);
  std::string config_path;
  app.add_option("--config", config_path,
                 "YAML file of options (keys as below with underscores; may hold a section per "
                 "stage); the command line overrides it")
      ->check(CLI::ExistingFile);

  std::map<std::string, std::string> texts;
  std::map<std::string, bool> flags;
  std::map<std::string, std::vector<std::string>> lists;
  std::map<std::string, CLI::Option*> cli_options;
  for (const std::string& name : order_) {
    Entry& e = entries_[name];
    std::string help = e.spec.help;
    if (e.bounds.declared && is_numeric(e.value) &&
        (!std::isinf(e.bounds.min) || !std::isinf(e.bounds.max))) {
      help += " [" + e.bounds.text() + "]";
    }
    if (std::holds_alternative<bool>(e.value)) {
      flags[name] = std::get<bool>(e.value);
      std::string flag_names = "--" + dashed(name) + ",!--no-" + dashed(name);
      help += std::get<bool>(e.value) ? " [default: on]" : " [default: off]";
      cli_options[name] = app.add_flag(flag_names, flags[name], help);
      continue;
    }
    std::string cli_name = e.spec.positional ? name : "--" + dashed(name);
    if (std::holds_alternative<StringList>(e.value)) {
      CLI::Option* option = app.add_option(cli_name, lists[name], help);
      option->type_name("<" + option_type_name(e.value) + ">");
      if (e.spec.required) option->required();
      cli_options[name] = option;
      continue;
    }
    CLI::Option* option = app.add_option(cli_name, texts[name], help);
    std::string shown = option_to_text(e.value);
    if (!shown.empty()) option->default_str(shown);
    option->type_name(e.spec.positional ? "" : "<" + option_type_name(e.value) + ">");
    if (e.spec.required) option->required();
    cli_options[name] = option;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      app.exit(e);
      return false;
    }
    throw Error(std::string(e.what()) + " (run with --help for the options)");
  }

  if (!config_path.empty()) apply_config_file(config_path);
  for (const auto& [name, option] : cli_options) {
    if (option->count() == 0) continue;
    Entry& e = entries_[name];
    OptionValue value = std::holds_alternative<bool>(e.value) ? OptionValue(flags[name])
                        : std::holds_alternative<StringList>(e.value)
                            ? OptionValue(StringList{lists[name]})
                            : parse_option_text(texts[name], e.value, "--" + dashed(name));
    set(name, std::move(value), OptionSource::kCommandLine);
  }
  return true;
}

void OptionSet::apply_config_file(const fs::path& path) {
  YAML::Node root = load_yaml_file(path);  // one document, each key once
  if (root.IsNull()) return;
  if (!root.IsMap()) throw Error(path.string() + ": a config file must be a map of option: value");

  auto apply_map = [&](const YAML::Node& map, const std::string& section) {
    for (const auto& item : map) {
      std::string key = underscored(item.first.as<std::string>());
      std::string where = path.string() + ":" + std::to_string(item.first.Mark().line + 1);
      if (section.empty() && is_config_section(key)) {
        if (!item.second.IsMap()) throw Error(where + ": section '" + key + "' must be a map");
        continue;  // this stage's own section is applied after the flat keys
      }
      auto it = entries_.find(key);
      if (it == entries_.end()) {
        throw Error(where + ": '" + key + "' is not an option of stage " + stage_ + suggest(key) +
                    "; autogdm-" + stage_ + " --help lists them");
      }
      if (std::holds_alternative<StringList>(it->second.value) && item.second.IsSequence()) {
        if (it->second.source == OptionSource::kCommandLine) continue;
        StringList list;
        for (const auto& element : item.second) {
          if (!element.IsScalar()) throw Error(where + ": option '" + key + "' lists strings");
          list.items.push_back(element.Scalar());
        }
        set(key, std::move(list), OptionSource::kConfig);
        continue;
      }
      if (!item.second.IsScalar()) {
        throw Error(where + ": option '" + key + "' needs a single value (a " +
                    option_type_name(it->second.value) + ")");
      }
      if (it->second.source == OptionSource::kCommandLine) continue;
      OptionValue value = parse_option_text(item.second.Scalar(), it->second.value,
                                            where + ": option '" + key + "'");
      set(key, std::move(value), OptionSource::kConfig, where + ": option '" + key + "'");
    }
  };
  try {
    apply_map(root, "");
    if (root[stage_] && root[stage_].IsMap()) apply_map(root[stage_], stage_);
  } catch (const YAML::Exception& e) {
    // e.g. a key that is itself a map or a list ("? a: 1"): yaml-cpp cannot make it a string
    throw Error(path.string() + ":" + std::to_string(e.mark.line + 1) +
                ": not a config entry (keys are option names, values single values): " + e.msg);
  }
}

void OptionSet::apply_record(const Json& record) {
  if (!record.contains("options") || !record.contains("explicit")) return;
  for (const Json& name_json : record.at("explicit")) {
    std::string name = name_json.get<std::string>();
    auto it = entries_.find(name);
    if (it == entries_.end() || !record.at("options").contains(name)) continue;
    if (it->second.source >= OptionSource::kRecorded) continue;
    set(name, option_from_json(record.at("options").at(name), it->second.value, name),
        OptionSource::kRecorded, "option " + name + " recorded in env.json");
  }
}

Json OptionSet::to_json() const {
  Json out = Json::object();
  for (const auto& [name, e] : entries_) {
    if (e.spec.provenance) out[name] = option_to_json(e.value);
  }
  return out;
}

Json OptionSet::explicit_names() const {
  Json out = Json::array();
  for (const auto& [name, e] : entries_) {
    if (e.spec.provenance && e.source != OptionSource::kDefault &&
        e.source != OptionSource::kPreset) {
      out.push_back(name);
    }
  }
  return out;
}

std::vector<const OptionSpec*> OptionSet::specs() const {
  std::vector<const OptionSpec*> out;
  for (const std::string& name : order_) out.push_back(&entries_.at(name).spec);
  return out;
}

std::string option_flag(const std::string& name) {
  return "--" + dashed(name);
}

}  // namespace autogdm
