#pragma once

#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "autogdm/pipeline/option_values.hpp"

namespace autogdm {

// Where an option's value came from; later sources win.
enum class OptionSource { kDefault, kPreset, kRecorded, kConfig, kCommandLine };

// The valid values of a numeric option: both ends of a MIN:MAX range and both sides of a size
// must lie within them. `special` is one value outside them that still means something ("0 =
// from env.json", "-1 = Otsu"). Every numeric option declares its bounds (Bounds::any() says so
// on purpose); a value outside them is an error naming the option and where it came from.
struct Bounds {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false, max_open = false;
  std::optional<double> special;
  bool declared = false;

  static Bounds any();
  static Bounds at_least(double v);  // [v, inf)
  static Bounds above(double v);     // (v, inf)
  Bounds at_most(double v) const;    // ... , v]
  Bounds below(double v) const;      // ... , v)
  Bounds or_value(double v) const;   // and v itself
  bool contains(double v) const;
  std::string text() const;  // "> 0 and <= 60", "1 to 64", "0, or 0.01 to 10"
};

struct OptionSpec {
  std::string
      name;  // snake_case: config key and JSON key; "--name-with-dashes" on the command line
  std::string help;
  OptionValue default_value;
  bool positional = false;
  bool required = false;
  bool provenance = true;  // recorded in env.json (paths of the run itself are not)
};

// A stage's options, declared once and used by the command line, YAML config files (--config) and
// the provenance record in env.json alike.
class OptionSet {
 public:
  explicit OptionSet(std::string stage) : stage_(std::move(stage)) {}

  // Numeric options (integers, numbers, ranges, sizes) need bounds; see Bounds.
  void declare(OptionSpec spec, Bounds bounds = {});

  template <class T>
  const T& get(const std::string& name) const {
    return std::get<T>(entry(name).value);
  }
  OptionSource source(const std::string& name) const { return entry(name).source; }
  bool has(const std::string& name) const { return entries_.count(name) > 0; }
  const std::string& stage() const { return stage_; }

  // Checks the value's type and bounds; errors name the option as `what` (default "--name").
  void set(const std::string& name, OptionValue value, OptionSource source,
           const std::string& what = {});
  // Parses `text` as the option's type, as the command line does.
  void set_text(const std::string& name, const std::string& text, OptionSource source);
  // Sets only if the value is still the declared default: for preset-dependent defaults.
  void set_preset_default(const std::string& name, OptionValue value);

  // Parses argv (argv[0] is the program). Returns false when --help or --version was printed.
  // Applies --config FILE between the defaults and the command line.
  bool parse_command_line(int argc, const char* const* argv, const std::string& description);
  // Keys are this stage's options, or a section named after a pipeline stage whose entries apply
  // when it is this stage. An unknown key is an error naming the file, line and key.
  void apply_config_file(const std::filesystem::path& path);
  // Options recorded in env.json by an earlier run of this stage (only the ones set explicitly).
  void apply_record(const Json& record);

  Json to_json() const;         // provenance options, every one resolved
  Json explicit_names() const;  // those not left at their default
  std::vector<const OptionSpec*> specs() const;
  const Bounds& bounds(const std::string& name) const { return entry(name).bounds; }

 private:
  struct Entry {
    OptionSpec spec;
    Bounds bounds;
    OptionValue value;
    OptionSource source = OptionSource::kDefault;
  };
  const Entry& entry(const std::string& name) const;
  std::string suggest(const std::string& unknown) const;

  std::string stage_;
  std::map<std::string, Entry> entries_;
  std::vector<std::string> order_;
};

// How an option named in its config form (`run_length`) is typed on the command line
// (`--run-length`), for messages.
std::string option_flag(const std::string& name);

}  // namespace autogdm
