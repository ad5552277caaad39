#include "params.hpp"

#include <cmath>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {

Params::Params(std::vector<ParamSpec> specs) : specs_(std::move(specs)) {
  for (const ParamSpec& s : specs_) values_[s.name] = s.default_value;
}

double Params::operator[](const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw Error("internal: no controller parameter " + name);
  return it->second;
}

void Params::set(const std::string& name, double value) {
  auto it = values_.find(name);
  if (it == values_.end()) throw Error("internal: no controller parameter " + name);
  it->second = value;
}

void Params::apply_json(const Json& values, const std::string& where) {
  if (!values.is_object()) {
    throw Error(where + ": parameters must be a JSON object of name: number");
  }
  for (const auto& [name, value] : values.items()) {
    auto it = values_.find(name);
    if (it == values_.end()) {
      std::string known;
      for (const ParamSpec& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
      throw Error(where + ": '" + name +
                  "' is not a parameter of this controller; known: " + known);
    }
    if (!value.is_number() || !std::isfinite(value.get<double>())) {
      throw Error(where + ": parameter '" + name + "' must be a finite number, not " +
                  value.dump());
    }
    it->second = value.get<double>();
  }
}

Json Params::to_json() const {
  Json j = Json::object();
  for (const auto& [name, value] : values_) j[name] = value;
  return j;
}

Json param_specs_to_json(const std::vector<ParamSpec>& specs) {
  Json list = Json::array();
  for (const ParamSpec& s : specs) {
    list.push_back({{"name", s.name},
                    {"default", s.default_value},
                    {"min", s.min},
                    {"max", s.max},
                    {"help", s.help},
                    {"evolve", s.evolve}});
  }
  return list;
}

std::vector<ParamSpec> param_specs_from_json(const Json& json, const std::string& where) {
  if (!json.is_array()) throw Error(where + ": parameter descriptions must be a JSON array");
  std::vector<ParamSpec> specs;
  for (const Json& item : json) {
    try {
      ParamSpec s;
      s.name = item.at("name").get<std::string>();
      s.default_value = item.at("default").get<double>();
      s.min = item.value("min", s.default_value);
      s.max = item.value("max", s.default_value);
      s.help = item.value("help", std::string());
      s.evolve = item.value("evolve", true);
      if (s.min > s.max) {
        throw Error(where + ": parameter '" + s.name + "' has min " + format_number(s.min) +
                    " > max " + format_number(s.max));
      }
      specs.push_back(std::move(s));
    } catch (const Json::exception& e) {
      throw Error(where + ": parameter description " + item.dump() +
                  " needs name and default (numbers for default, min, max): " + e.what());
    }
  }
  return specs;
}

}  // namespace autogdm
