#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// The facts of an environment folder that stages share, typed, each with one owner, read from
// env.json in one place (EnvironmentRecord::read). The stage runner writes env.json; a stage
// writes the facts it owns through its result record (e.g. envgen: EnvironmentGrid::to_json()).
//
//   fact                  owner     where in env.json
//   grid (cell, size,     envgen    stages.envgen.result.grid
//     origin, height)
//   wall surfaces         stl       stages.stl.result.walls
//   inlet and outlet      case      boundaries.json, stages.case.result
//   gas source            disperse  stages.disperse.result.source
//
// A later stage given a value for a fact it does not own (stl --cell) takes the owner's value
// and fails, naming both, when they differ (EnvironmentRecord::owned_value).

// The plan grid: occupancy.png's pixels are its cells.
struct EnvironmentGrid {
  double cell = 0;                 // m
  int width = 0, height = 0;       // cells along x and y (occupancy.png's size)
  std::array<double, 3> origin{};  // m, the corner of cell (0, 0)
  double height_m = 0;             // the extrusion height, m
  Json to_json() const;            // envgen's result "grid"
  static EnvironmentGrid from_json(const Json& j, const std::string& where);
};

// One flat surface of the flow volume's walls (an inlet or outlet candidate).
struct WallSurface {
  std::string name;
  std::array<double, 2> from{}, to{};  // m, the segment in plan
  double area_m2 = 0;
  std::array<double, 3> outward_normal{};
  Json json;  // the whole record, as stl wrote it
};

class EnvironmentRecord {
 public:
  // DIR/env.json, checked (format version, cell sizes); an empty record when there is none.
  static EnvironmentRecord read(const std::filesystem::path& dir);

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path file() const;
  const Json& json() const { return env_; }
  bool has_stage(const std::string& stage) const;
  // A stage's whole record ({options, result, outputs, ...}), or null.
  Json stage(const std::string& stage) const;
  // A stage's result record, or null.
  Json result(const std::string& stage) const;

  // envgen's grid; nullopt without an envgen record (an imported environment).
  const std::optional<EnvironmentGrid>& grid() const { return grid_; }
  // envgen's grid; throws naming env.json and who needs it when there is none.
  const EnvironmentGrid& require_grid(const std::string& needed_by) const;
  // stl's wall surfaces; throws naming env.json when stl has not run.
  std::vector<WallSurface> walls(const std::string& needed_by) const;
  // The surface called NAME, or nullopt.
  std::optional<WallSurface> wall(const std::string& name) const;

  // A fact OWNER records as OWNED, given again as option --OPTION (GIVEN > 0; 0 = not given):
  // returns OWNED, or throws naming both values when they differ.
  double owned_value(double given, double owned, const std::string& option,
                     const std::string& owner, const std::string& why) const;

 private:
  std::filesystem::path dir_;
  Json env_ = Json::object();
  std::optional<EnvironmentGrid> grid_;
};

}  // namespace autogdm
