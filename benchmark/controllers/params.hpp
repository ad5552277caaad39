#pragma once

#include <map>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// A tunable controller parameter with the range evolution may search (autogdm evolve).
struct ParamSpec {
  std::string name;
  double default_value = 0;
  double min = 0, max = 0;
  std::string help;
  bool evolve = true;  // part of the genome by default
};

// Parameter values of one controller, by name, always complete: the defaults, then a named
// preset, then overrides from JSON.
class Params {
 public:
  Params() = default;
  explicit Params(std::vector<ParamSpec> specs);

  double operator[](const std::string& name) const;
  void set(const std::string& name, double value);
  // Applies {"name": number, ...}; an unknown name or a non-number is an error naming `where`.
  void apply_json(const Json& values, const std::string& where);
  const std::vector<ParamSpec>& specs() const { return specs_; }
  Json to_json() const;

 private:
  std::vector<ParamSpec> specs_;
  std::map<std::string, double> values_;
};

Json param_specs_to_json(const std::vector<ParamSpec>& specs);
std::vector<ParamSpec> param_specs_from_json(const Json& json, const std::string& where);

}  // namespace autogdm
