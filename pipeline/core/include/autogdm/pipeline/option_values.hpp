#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// "3" or "1:5"; both ends inclusive.
struct IntRange {
  long long min = 0, max = 0;
  bool operator==(const IntRange&) const = default;
};
// "0.8" or "0.8:1.2".
struct DoubleRange {
  double min = 0, max = 0;
  bool operator==(const DoubleRange&) const = default;
};
// "10x10", in metres.
struct Size2 {
  double x = 0, y = 0;
  bool operator==(const Size2&) const = default;
};

// A repeatable option ("--controller a --controller b"; a YAML sequence in config files).
struct StringList {
  std::vector<std::string> items;
  bool operator==(const StringList&) const = default;
};

using OptionValue =
    std::variant<bool, long long, double, std::string, IntRange, DoubleRange, Size2, StringList>;

// One text form for the command line and config files, one JSON form for provenance records;
// `like` selects the type. Errors name `what` (the option).
OptionValue parse_option_text(std::string_view text, const OptionValue& like,
                              std::string_view what);
OptionValue option_from_json(const Json& json, const OptionValue& like, std::string_view what);
Json option_to_json(const OptionValue& value);
std::string option_to_text(const OptionValue& value);
std::string option_type_name(const OptionValue& value);

}  // namespace autogdm
