#include "autogdm/pipeline/option_values.hpp"

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

std::pair<std::string_view, std::string_view> split_once(std::string_view text, char separator) {
  size_t at = text.find(separator);
  if (at == std::string_view::npos) return {text, text};
  return {text.substr(0, at), text.substr(at + 1)};
}

}  // namespace

OptionValue parse_option_text(std::string_view text, const OptionValue& like,
                              std::string_view what) {
  std::string name(what);
  return std::visit(
      Overloaded{
          [&](bool) -> OptionValue {
            if (text == "true" || text == "1" || text == "yes" || text == "on") return true;
            if (text == "false" || text == "0" || text == "no" || text == "off") return false;
            throw Error(name + ": '" + std::string(text) + "' is not true or false");
          },
          [&](long long) -> OptionValue { return parse_integer(text, name); },
          [&](double) -> OptionValue { return parse_double(text, name); },
          [&](const std::string&) -> OptionValue { return std::string(text); },
          [&](IntRange) -> OptionValue {
            auto [lo, hi] = split_once(text, ':');
            IntRange r{parse_integer(lo, name), parse_integer(hi, name)};
            if (r.min > r.max)
              throw Error(name + ": range '" + std::string(text) + "' has min > max");
            return r;
          },
          [&](DoubleRange) -> OptionValue {
            auto [lo, hi] = split_once(text, ':');
            DoubleRange r{parse_double(lo, name), parse_double(hi, name)};
            if (r.min > r.max)
              throw Error(name + ": range '" + std::string(text) + "' has min > max");
            return r;
          },
          [&](Size2) -> OptionValue {
            size_t at = text.find_first_of("xX");
            if (at == std::string_view::npos) {
              throw Error(name + ": '" + std::string(text) + "' is not a size like 10x10 (metres)");
            }
            return Size2{parse_double(text.substr(0, at), name),
                         parse_double(text.substr(at + 1), name)};
          },
          [&](const StringList&) -> OptionValue { return StringList{{std::string(text)}}; },
      },
      like);
}

Json option_to_json(const OptionValue& value) {
  return std::visit(Overloaded{
                        [](bool v) { return Json(v); },
                        [](long long v) { return Json(v); },
                        [](double v) { return Json(v); },
                        [](const std::string& v) { return Json(v); },
                        [](IntRange v) {
                          return Json::array({v.min, v.max});
                        },
                        [](DoubleRange v) {
                          return Json::array({v.min, v.max});
                        },
                        [](Size2 v) {
                          return Json::array({v.x, v.y});
                        },
                        [](const StringList& v) { return Json(v.items); },
                    },
                    value);
}

OptionValue option_from_json(const Json& json, const OptionValue& like, std::string_view what) {
  std::string name(what);
  try {
    return std::visit(
        Overloaded{
            [&](bool) -> OptionValue { return json.get<bool>(); },
            [&](long long) -> OptionValue { return json.get<long long>(); },
            [&](double) -> OptionValue { return json.get<double>(); },
            [&](const std::string&) -> OptionValue { return json.get<std::string>(); },
            [&](IntRange) -> OptionValue {
              return IntRange{json.at(0).get<long long>(), json.at(1).get<long long>()};
            },
            [&](DoubleRange) -> OptionValue {
              return DoubleRange{json.at(0).get<double>(), json.at(1).get<double>()};
            },
            [&](Size2) -> OptionValue {
              return Size2{json.at(0).get<double>(), json.at(1).get<double>()};
            },
            [&](const StringList&) -> OptionValue {
              return StringList{json.get<std::vector<std::string>>()};
            },
        },
        like);
  } catch (const Json::exception&) {
    throw Error(name + ": recorded value " + json.dump() + " is not a " + option_type_name(like));
  }
}

std::string option_to_text(const OptionValue& value) {
  return std::visit(Overloaded{
                        [](bool v) { return std::string(v ? "true" : "false"); },
                        [](long long v) { return std::to_string(v); },
                        [](double v) { return format_number(v); },
                        [](const std::string& v) { return v; },
                        [](IntRange v) {
                          return v.min == v.max
                                     ? std::to_string(v.min)
                                     : std::to_string(v.min) + ":" + std::to_string(v.max);
                        },
                        [](DoubleRange v) {
                          return v.min == v.max ? format_number(v.min)
                                                : format_number(v.min) + ":" + format_number(v.max);
                        },
                        [](Size2 v) { return format_number(v.x) + "x" + format_number(v.y); },
                        [](const StringList& v) {
                          std::string text;
                          for (const std::string& item : v.items) {
                            if (!text.empty()) text += ", ";
                            text += item;
                          }
                          return text;
                        },
                    },
                    value);
}

std::string option_type_name(const OptionValue& value) {
  static const char* names[] = {"boolean",
                                "integer",
                                "number",
                                "string",
                                "integer range (a:b)",
                                "number range (a:b)",
                                "size (WxH metres)",
                                "list (repeat the option)"};
  return names[value.index()];
}

}  // namespace autogdm
