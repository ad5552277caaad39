#include "autogdm/pipeline/environment.hpp"

#include <cmath>
#include <functional>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/stage.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

Json load_env(const fs::path& path) {
  if (!fs::exists(path)) return Json::object();
  Json env = read_json_file(path);
  if (!env.is_object()) throw Error(path.string() + ": expected a JSON object");
  for (const char* key : {"stages", "import"})
    if (env.contains(key) && !env[key].is_object())
      throw Error(path.string() + ": \"" + key + "\" must be an object of records, not " +
                  std::string(env[key].type_name()) + "; the record is damaged");
  if (env.contains("stages"))
    for (const auto& [name, record] : env["stages"].items())
      if (!record.is_object())
        throw Error(path.string() + ": stages." + name + " must be an object, not " +
                    std::string(record.type_name()) + "; the record is damaged");
  if (env.contains("format_version")) {
    const Json& v = env["format_version"];
    if (!v.is_number_integer() || v.get<long long>() < 1)
      throw Error(path.string() + ": format_version must be a whole number from 1, not " +
                  v.dump());
    if (v.get<long long>() > kEnvFormatVersion)
      throw Error(path.string() + ": format_version " + v.dump() +
                  " is newer than this autogdm reads (" + std::to_string(kEnvFormatVersion) +
                  "); use a newer autogdm");
  }
  // A cell size any stage's result recorded must make sense, or later stages would build a mirrored
  // or absurd grid from it.
  std::function<void(const Json&, const std::string&)> check_cells = [&](const Json& j,
                                                                         const std::string& at) {
    if (!j.is_object()) return;
    for (const auto& [key, value] : j.items()) {
      if (key == "cell" && value.is_number()) {
        double cell = value.get<double>();
        if (!(cell > 0 && cell <= 10))
          throw Error(path.string() + ": " + at + "cell is " + value.dump() +
                      " m; a cell size is positive and at most 10 m");
      }
      check_cells(value, at + key + ".");
    }
  };
  if (env.contains("stages") && env["stages"].is_object()) {
    for (const auto& [name, record] : env["stages"].items())  // results, not options (0: default)
      if (record.is_object() && record.contains("result"))
        check_cells(record["result"], "stages." + name + ".result.");
  }
  return env;
}

std::array<double, 2> pair_of(const Json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>()};
}

}  // namespace

Json EnvironmentGrid::to_json() const {
  return {{"cell", cell},         {"width", width},
          {"height", height},     {"origin", {origin[0], origin[1], origin[2]}},
          {"height_m", height_m}, {"image_row_0", "top (largest y)"}};
}

EnvironmentGrid EnvironmentGrid::from_json(const Json& j, const std::string& where) {
  EnvironmentGrid g;
  try {
    g.cell = j.at("cell").get<double>();
    g.width = j.at("width").get<int>();
    g.height = j.at("height").get<int>();
    g.height_m = j.at("height_m").get<double>();
    if (j.contains("origin"))
      for (size_t a = 0; a < 3; ++a) g.origin[a] = j["origin"].at(a).get<double>();
  } catch (const Json::exception& e) {
    throw Error(where + ": damaged grid record: " + e.what());
  }
  return g;
}

EnvironmentRecord EnvironmentRecord::read(const fs::path& dir) {
  EnvironmentRecord r;
  r.dir_ = dir;
  r.env_ = load_env(r.file());
  Json envgen = r.result("envgen");
  if (envgen.is_object() && envgen.contains("grid"))
    r.grid_ = EnvironmentGrid::from_json(envgen["grid"],
                                         r.file().string() + " stages.envgen.result.grid");
  return r;
}

fs::path EnvironmentRecord::file() const {
  return dir_ / kEnvFileName;
}

bool EnvironmentRecord::has_stage(const std::string& stage) const {
  return env_.contains("stages") && env_["stages"].is_object() && env_["stages"].contains(stage);
}

Json EnvironmentRecord::stage(const std::string& stage) const {
  return has_stage(stage) ? env_["stages"][stage] : Json(nullptr);
}

Json EnvironmentRecord::result(const std::string& stage) const {
  Json record = this->stage(stage);
  return record.is_object() && record.contains("result") ? record["result"] : Json(nullptr);
}

const EnvironmentGrid& EnvironmentRecord::require_grid(const std::string& needed_by) const {
  if (!grid_)
    throw Error(file().string() + ": no envgen record (grid and height) for " + needed_by +
                "; run autogdm envgen first");
  return *grid_;
}

std::vector<WallSurface> EnvironmentRecord::walls(const std::string& needed_by) const {
  Json stl = result("stl");
  if (stl.is_null())
    throw Error(file().string() + ": no stl record for " + needed_by + "; run autogdm stl first");
  std::vector<WallSurface> out;
  try {
    for (const Json& w : stl.at("walls")) {
      WallSurface s;
      s.name = w.at("name").get<std::string>();
      s.from = pair_of(w.at("from"));
      s.to = pair_of(w.at("to"));
      s.area_m2 = w.at("area_m2").get<double>();
      for (size_t a = 0; a < 3; ++a)
        s.outward_normal[a] = w.at("outward_normal").at(a).get<double>();
      s.json = w;
      out.push_back(std::move(s));
    }
  } catch (const Json::exception& e) {
    throw Error(file().string() + ": damaged stl wall record: " + e.what());
  }
  return out;
}

std::optional<WallSurface> EnvironmentRecord::wall(const std::string& name) const {
  if (result("stl").is_null()) return std::nullopt;
  for (WallSurface& w : walls("a wall surface"))
    if (w.name == name) return w;
  return std::nullopt;
}

double EnvironmentRecord::owned_value(double given, double owned, const std::string& option,
                                      const std::string& owner, const std::string& why) const {
  if (given > 0 && std::abs(given - owned) > 1e-9 * std::max(1.0, owned)) {
    std::string name = option;
    throw Error("--" + option + " " + format_number(given) + " m conflicts with the " + name +
                " of " + format_number(owned) + " m that " + owner + " recorded in " +
                file().string() + " (" + why + "); leave --" + option + " out, or run autogdm " +
                owner + " again with it");
  }
  return owned;
}

}  // namespace autogdm
