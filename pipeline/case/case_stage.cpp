#include "case_stage.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/pipeline/random.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

void declare(OptionSet& o) {
  o.declare(
      {"dir", "environment folder holding flow_volume.stl", std::string(), true, true, false});
  o.declare({"seed", "random seed of the boundary choice and inlet speed", 1LL});
  o.declare(
      {"candidates", "inlet/outlet candidates: the n largest vertical surfaces by area", 10LL});
  o.declare({"inlet", "surface to use as inlet (e.g. wall_3); empty = drawn", std::string()});
  o.declare({"outlet", "surface to use as outlet; empty = drawn", std::string()});
  o.declare({"inlet_speed", "inlet speed in m/s, or MIN:MAX drawn per environment",
             DoubleRange{1.0, 1.0}});
  o.declare({"turbulence_intensity", "inlet turbulence intensity I (k = 1.5 (U I)^2)", 0.05});
  o.declare(
      {"length_scale", "inlet turbulence length scale L in m (epsilon = Cmu^0.75 k^1.5 / L)", 0.1});
  o.declare({"background_cell", "blockMesh cell size in m", 0.2});
  o.declare({"surface_level", "snappyHexMesh refinement level at the surfaces", 1LL});
}

void resolve(OptionSet& o) {
  if (o.get<long long>("candidates") < 2)
    throw Error("--candidates must be at least 2 (an inlet and an outlet)");
  if (o.get<DoubleRange>("inlet_speed").min <= 0) throw Error("--inlet-speed must be positive");
  if (o.get<double>("background_cell") <= 0) throw Error("--background-cell must be positive");
  if (o.get<long long>("surface_level") < 0 || o.get<long long>("surface_level") > 4) {
    throw Error("--surface-level must be within 0..4");
  }
  if (!o.get<std::string>("inlet").empty() &&
      o.get<std::string>("inlet") == o.get<std::string>("outlet")) {
    throw Error("--inlet and --outlet name the same surface '" + o.get<std::string>("inlet") + "'");
  }
}

// The free cell farthest from any wall (ties: the first met), nudged off the mesh planes.
std::array<double, 3> location_in_mesh(const OccupancyGrid& grid, double cell, double height) {
  std::vector<int> distance(grid.cells.size(), -1);
  std::deque<int> queue;
  for (int i = 0; i < int(grid.cells.size()); ++i) {
    if (!grid.cells[size_t(i)]) {
      distance[size_t(i)] = 0;
      queue.push_back(i);
    }
  }
  int best = -1;
  while (!queue.empty()) {
    int c = queue.front();
    queue.pop_front();
    int x = c % grid.width, y = c / grid.width;
    const int d[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& o : d) {
      int a = x + o[0], b = y + o[1];
      if (!grid.inside(a, b)) continue;
      int n = b * grid.width + a;
      if (distance[size_t(n)] >= 0) continue;
      distance[size_t(n)] = distance[size_t(c)] + 1;
      queue.push_back(n);
      if (best < 0 || distance[size_t(n)] > distance[size_t(best)]) best = n;
    }
  }
  if (best < 0) throw Error("occupancy.png has no free cell for snappyHexMesh's locationInMesh");
  int x = best % grid.width, y = best / grid.width;
  return {(x + 0.5) * cell + 0.0123 * cell, (y + 0.5) * cell + 0.0137 * cell,
          0.5 * height + 0.0111};
}

}  // namespace

CaseChoice choose_case(const fs::path& dir, const OptionSet& o, int attempt) {
  Json stl = stage_record(dir, "stl");
  if (stl.is_null())
    throw Error((dir / kEnvFileName).string() + ": no stl record; run autogdm stl first");
  const Json& result = stl["result"];
  double height = result["height_m"].get<double>(), cell = result["cell"].get<double>();
  struct Candidate {
    std::string name;
    double area;
  };
  std::vector<Candidate> walls;
  for (const Json& w : result["walls"])
    walls.push_back({w["name"].get<std::string>(), w["area_m2"].get<double>()});
  // Largest first; equal areas in name order, so the ranking is deterministic.
  std::stable_sort(walls.begin(), walls.end(),
                   [](const Candidate& a, const Candidate& b) { return a.area > b.area; });
  size_t n = std::min<size_t>(walls.size(), size_t(o.get<long long>("candidates")));
  if (n < 2)
    throw Error((dir / "flow_volume.stl").string() +
                ": fewer than two vertical surfaces to choose from");
  std::vector<Candidate> candidates(walls.begin(), walls.begin() + long(n));

  uint64_t seed = uint64_t(o.get<long long>("seed"));
  Rng rng(mix_seed(seed, 0xb0da + uint64_t(attempt)));
  auto known = [&](const std::string& name) {
    for (const Json& w : result["walls"]) {
      if (w["name"] == name) return true;
    }
    return false;
  };
  std::string inlet = o.get<std::string>("inlet"), outlet = o.get<std::string>("outlet");
  for (const std::string& name : {inlet, outlet}) {
    if (!name.empty() && !known(name)) {
      throw Error("--inlet/--outlet '" + name +
                  "' is not a vertical surface of flow_volume.stl (wall_0 .. wall_" +
                  std::to_string(walls.size() - 1) + ")");
    }
  }
  if (attempt > 0 || inlet.empty() || outlet.empty()) {
    // Draw among the candidates, never the same surface twice; a given name stays fixed.
    std::vector<std::string> pool;
    for (const Candidate& c : candidates) pool.push_back(c.name);
    if (inlet.empty() || attempt > 0) {
      std::vector<std::string> options;
      for (const std::string& p : pool) {
        if (p != outlet || outlet.empty()) options.push_back(p);
      }
      inlet = options[size_t(rng.uniform_int(0, int64_t(options.size()) - 1))];
    }
    if (outlet.empty() || attempt > 0 || outlet == inlet) {
      std::vector<std::string> options;
      for (const std::string& p : pool) {
        if (p != inlet) options.push_back(p);
      }
      outlet = options[size_t(rng.uniform_int(0, int64_t(options.size()) - 1))];
    }
  }
  DoubleRange speeds = o.get<DoubleRange>("inlet_speed");
  double speed = speeds.min == speeds.max ? speeds.min : rng.uniform(speeds.min, speeds.max);

  FoamCaseSpec spec;
  spec.case_dir = dir / "case";
  spec.stl = dir / "flow_volume.stl";
  spec.patches = {"floor", "ceiling"};
  for (const Json& w : result["walls"]) spec.patches.push_back(w["name"].get<std::string>());
  spec.inlet = inlet;
  spec.outlet = outlet;
  spec.inlet_speed = speed;
  set_inlet_turbulence(spec, o.get<double>("turbulence_intensity"), o.get<double>("length_scale"));
  OccupancyGrid grid = read_occupancy_png(dir / "occupancy.png");
  double b = o.get<double>("background_cell");
  // The background box starts one background cell outside the volume, on the cell lattice, so
  // refined cells line up with the walls.
  spec.box_min = {-b, -b, -b};
  spec.box_max = {std::ceil(grid.width * cell / b - 1e-9) * b + b,
                  std::ceil(grid.height * cell / b - 1e-9) * b + b,
                  std::ceil(height / b - 1e-9) * b + b};
  spec.background_cell = b;
  spec.surface_level = int(o.get<long long>("surface_level"));
  spec.location_in_mesh = location_in_mesh(grid, cell, height);

  Json list = Json::array();
  for (const Candidate& c : candidates) list.push_back({{"name", c.name}, {"area_m2", c.area}});
  double inlet_area = 0;
  for (const Json& w : result["walls"]) {
    if (w["name"] == inlet) inlet_area = w["area_m2"].get<double>();
  }
  Json boundaries = {{"candidates", list},
                     {"inlet", inlet},
                     {"outlet", outlet},
                     {"inlet_speed", speed},
                     {"inlet_area_m2", inlet_area},
                     {"k_inlet", spec.k_inlet},
                     {"epsilon_inlet", spec.epsilon_inlet},
                     {"seed", seed},
                     {"attempt", attempt},
                     {"walls", "every other surface, floor and ceiling"}};
  return {spec, boundaries};
}

namespace {

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  CaseChoice choice = choose_case(dir, o, 0);
  fs::remove_all(dir / "case");
  write_openfoam_case(choice.spec);
  write_json_file(dir / "boundaries.json", choice.boundaries);
  log.info("case/: inlet " + choice.spec.inlet + " at " + format_number(choice.spec.inlet_speed) +
           " m/s, outlet " + choice.spec.outlet + ", " +
           std::to_string(choice.spec.patches.size()) + " surfaces; locationInMesh (" +
           format_significant(choice.spec.location_in_mesh[0], 4) + ", " +
           format_significant(choice.spec.location_in_mesh[1], 4) + ", " +
           format_significant(choice.spec.location_in_mesh[2], 4) + ")");
  return choice.boundaries;
}

}  // namespace

const Stage& case_stage() {
  static const Stage stage{
      "case",
      "autogdm case: choose inlet and outlet and write a complete OpenFOAM case in case/",
      "dir",
      declare,
      resolve,
      [](const OptionSet&) {
        return std::vector<fs::path>{"flow_volume.stl", "occupancy.png"};
      },
      {"boundaries.json", "case/system/snappyHexMeshDict", "case/system/controlDict", "case/0/U"},
      run};
  return stage;
}

}  // namespace autogdm
