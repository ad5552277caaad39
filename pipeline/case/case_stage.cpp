#include "case_stage.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/option_binding.hpp"
#include "autogdm/pipeline/random.hpp"
#include "openings.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

// Every option of the stage, typed (bound in bind()).
struct CaseSettings {
  std::string dir{};
  long long seed{};
  long long candidates{};
  std::string inlet{};
  std::string outlet{};
  DoubleRange inlet_speed{};
  double inlet_flow{};
  double air_changes{};
  double max_speed_ratio{};
  double min_opening_width{};
  std::string boundary_pool{};
  double turbulence_intensity{};
  double length_scale{};
  long long retry_pairs{};
  double background_cell{};
  long long surface_level{};
  long long floor_level{};
  long long cells_between_levels{};
  double wall_band{};
  std::string snap{};
};

void bind(OptionBinding<CaseSettings>& b) {
  b.add({"dir", "environment folder holding flow_volume.stl", std::string(), true, true, false},
        &CaseSettings::dir);
  b.add({"seed", "random seed of the boundary choice and inlet speed", 1LL}, &CaseSettings::seed,
        Bounds::any());
  b.add({"candidates", "inlet/outlet candidates: the n largest vertical surfaces by area", 10LL},
        &CaseSettings::candidates, Bounds::at_least(2).at_most(1000));
  b.add({"inlet", "surface to use as inlet (e.g. wall_3); empty = drawn", std::string()},
        &CaseSettings::inlet);
  b.add({"outlet", "surface to use as outlet; empty = drawn", std::string()},
        &CaseSettings::outlet);
  b.add({"inlet_speed", "inlet speed in m/s, or MIN:MAX drawn per environment",
         DoubleRange{1.0, 1.0}},
        &CaseSettings::inlet_speed, Bounds::above(0).at_most(100));
  b.add({"inlet_flow",
         "inlet volumetric flow in m^3/s instead of --inlet-speed (speed = flow / inlet area); "
         "0 = use --inlet-speed",
         0.0},
        &CaseSettings::inlet_flow, Bounds::at_least(0).at_most(10000));
  b.add({"air_changes",
         "air changes per hour instead of --inlet-speed (flow = ACH x volume / 3600); 0 = use "
         "--inlet-speed",
         0.0},
        &CaseSettings::air_changes, Bounds::at_least(0).at_most(1000));
  b.add({"max_speed_ratio",
         "refuse pairs whose narrowest passage would carry more than this x the inlet speed "
         "(inlet area / passage area); another pair is drawn",
         5.0},
        &CaseSettings::max_speed_ratio, Bounds::at_least(1).at_most(1000));
  b.add({"min_opening_width", "inlet/outlet candidates are at least this long in m", 1.0},
        &CaseSettings::min_opening_width, Bounds::at_least(0).at_most(1000));
  b.add({"boundary_pool",
         "inlet/outlet candidates: all (every vertical surface) or envelope (the building's "
         "outer walls only)",
         std::string("all")},
        &CaseSettings::boundary_pool);
  b.add({"turbulence_intensity", "inlet turbulence intensity I (k = 1.5 (U I)^2)", 0.05},
        &CaseSettings::turbulence_intensity, Bounds::above(0).at_most(1));
  b.add(
      {"length_scale", "inlet turbulence length scale L in m (epsilon = Cmu^0.75 k^1.5 / L)", 0.1},
      &CaseSettings::length_scale, Bounds::above(0).at_most(10));
  b.add({"retry_pairs",
         "further boundary pairs drawn now (seeded) for solve's retries after a divergence; "
         "recorded in env.json, so the solve takes them without the case stage's code",
         2LL},
        &CaseSettings::retry_pairs, Bounds::at_least(0).at_most(99));
  b.add({"background_cell", "blockMesh cell size in m", 0.2}, &CaseSettings::background_cell,
        Bounds::at_least(0.02).at_most(2));
  b.add({"surface_level", "snappyHexMesh refinement level at the vertical surfaces", 1LL},
        &CaseSettings::surface_level, Bounds::at_least(0).at_most(4));
  b.add({"floor_level",
         "snappyHexMesh refinement level at the floor and ceiling; -1 = --surface-level "
         "(0 is 35 % cheaper but less steady and less mesh-independent: docs/solve.md)",
         -1LL},
        &CaseSettings::floor_level, Bounds::at_least(0).at_most(4).or_value(-1));
  b.add({"cells_between_levels",
         "snappyHexMesh nCellsBetweenLevels: fine cells around every surface before the mesh "
         "coarsens (3 keeps the wind within 10 % of a halved mesh; 2 was the default before "
         "2026-12-22: docs/solve.md)",
         3LL},
        &CaseSettings::cells_between_levels, Bounds::at_least(1).at_most(8));
  b.add({"wall_band",
         "metres around the walls and obstacles (walls.stl) meshed at --surface-level, the floor "
         "and ceiling keeping their band; 0 = only --cells-between-levels (docs/solve.md)",
         0.0},
        &CaseSettings::wall_band, Bounds::at_least(0).at_most(10));
  b.add({"snap",
         "snappyHexMesh snapping: on, off, or auto (off where the castellated mesh is already "
         "the exact flow volume: walls and ceiling on the refined cell lattice)",
         std::string("on")},
        &CaseSettings::snap);
}

// k and epsilon at the inlet must stay above OpenFOAM's floor, or the first iteration divides
// zero by zero; CAUSE names the option that set the speed.
void check_inlet_turbulence(const FoamCaseSpec& spec, const std::string& cause) {
  if (spec.k_inlet >= kFoamTurbulenceFloor && spec.epsilon_inlet >= kFoamTurbulenceFloor) return;
  throw Error(cause + " with --turbulence-intensity and --length-scale gives an inlet k of " +
              format_significant(spec.k_inlet, 3) + " m^2/s^2 and epsilon of " +
              format_significant(spec.epsilon_inlet, 3) + " m^2/s^3, below the 1e-15 OpenFOAM's " +
              "k-epsilon model takes (k = 1.5 (U I)^2, epsilon = 0.09^0.75 k^1.5 / L): the solve " +
              "would divide by zero; give a faster inlet or a larger intensity");
}

void declare(OptionSet& o) {
  OptionBinding<CaseSettings>::declare(o, bind);
}

void resolve(OptionSet& o) {
  const CaseSettings args = OptionBinding<CaseSettings>::read(o, bind);
  if (args.candidates < 2) throw Error("--candidates must be at least 2 (an inlet and an outlet)");
  if (args.inlet_speed.min <= 0) throw Error("--inlet-speed must be positive");
  if (args.inlet_flow < 0 || args.air_changes < 0)
    throw Error("--inlet-flow and --air-changes must not be negative");
  if (args.inlet_flow > 0 && args.air_changes > 0)
    throw Error("give either --inlet-flow or --air-changes, not both");
  if ((args.inlet_flow > 0 || args.air_changes > 0) &&
      o.source("inlet_speed") != OptionSource::kDefault)
    throw Error("--inlet-speed and --inlet-flow/--air-changes both set the inlet speed; give one");
  if (!(args.max_speed_ratio >= 1)) throw Error("--max-speed-ratio must be at least 1");
  const std::string& pool = args.boundary_pool;
  if (pool != "all" && pool != "envelope")
    throw Error("--boundary-pool must be all or envelope, not '" + pool + "'");
  const std::string& snap = args.snap;
  if (snap != "auto" && snap != "on" && snap != "off")
    throw Error("--snap must be auto, on or off, not '" + snap + "'");
  if (args.floor_level > args.surface_level) {
    throw Error("--floor-level must be -1 (as --surface-level) or within 0..--surface-level");
  }
  if (!args.inlet.empty() && args.inlet == args.outlet) {
    throw Error("--inlet and --outlet name the same surface '" + args.inlet + "'");
  }
  // What OpenFOAM cannot take is refused here, before any stage of a run writes (issue 35 item 6).
  if (std::string why = openfoam_path_problem(args.dir); !why.empty())
    throw Error("the environment folder " + why);
  if (args.inlet_flow == 0 && args.air_changes == 0) {
    FoamCaseSpec slowest;
    slowest.inlet_speed = args.inlet_speed.min;
    set_inlet_turbulence(slowest, args.turbulence_intensity, args.length_scale);
    check_inlet_turbulence(slowest, "--inlet-speed " + format_number(args.inlet_speed.min));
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
  const CaseSettings args = OptionBinding<CaseSettings>::read(o, bind);
  EnvironmentRecord env = EnvironmentRecord::read(dir);
  const EnvironmentGrid& owned = env.require_grid("the case stage");
  double height = owned.height_m, cell = owned.cell;
  const Json result = env.result("stl");
  if (result.is_null()) throw Error(env.file().string() + ": no stl record; run autogdm stl first");
  // The case's patches are flow_volume.stl's named solids (one per wall, the floor, the
  // ceiling); a binary STL has no names, and snappyHexMesh would fail on them much later.
  if (result.value("format", std::string()) == "binary")
    throw Error((dir / "flow_volume.stl").string() +
                ": written by autogdm stl --binary, which keeps no solid names, and the case "
                "needs one per wall for its inlet, outlet and walls; rerun autogdm stl " +
                dir.string() + " without --binary (--no-binary)");
  struct Candidate {
    std::string name;
    double area;
  };
  std::vector<Candidate> walls;
  OccupancyGrid grid = read_occupancy_png(dir / "occupancy.png");
  double min_width = args.min_opening_width;
  bool envelope = args.boundary_pool == "envelope";
  std::map<std::string, Json> wall_by_name;
  for (const Json& w : result["walls"]) wall_by_name[w["name"].get<std::string>()] = w;
  int too_narrow = 0, interior = 0;
  for (const Json& w : result["walls"]) {
    double length = w.value("length_m", w["area_m2"].get<double>() / height);
    if (length < min_width - 1e-9) {
      ++too_narrow;
      continue;
    }
    if (envelope && !on_envelope(grid, cell, w)) {
      ++interior;
      continue;
    }
    walls.push_back({w["name"].get<std::string>(), w["area_m2"].get<double>()});
  }
  // Largest first; equal areas in name order, so the ranking is deterministic.
  std::stable_sort(walls.begin(), walls.end(),
                   [](const Candidate& a, const Candidate& b) { return a.area > b.area; });
  size_t n = std::min<size_t>(walls.size(), size_t(args.candidates));
  if (n < 2)
    throw Error((dir / "flow_volume.stl").string() + ": fewer than two vertical surfaces of at " +
                "least --min-opening-width " + format_number(min_width) + " m" +
                (envelope ? " on the building's envelope" : "") + " to choose from (" +
                std::to_string(too_narrow) + " narrower" +
                (envelope ? ", " + std::to_string(interior) + " interior" : "") + ")");
  std::vector<Candidate> candidates(walls.begin(), walls.begin() + long(n));

  uint64_t seed = uint64_t(args.seed);
  Rng rng(mix_seed(seed, 0xb0da + uint64_t(attempt)));
  auto known = [&](const std::string& name) { return wall_by_name.count(name) > 0; };
  std::string inlet = args.inlet, outlet = args.outlet;
  for (const std::string& name : {inlet, outlet}) {
    if (!name.empty() && !known(name)) {
      throw Error("--inlet/--outlet '" + name +
                  "' is not a vertical surface of flow_volume.stl (wall_0 .. wall_" +
                  std::to_string(result["walls"].size() - 1) + ")");
    }
  }
  // Every ordered pair the options allow, in an order drawn from the seed (and attempt); the
  // first whose narrowest passage keeps the expected speed within --max-speed-ratio x the inlet
  // speed is taken. A given name stays fixed (on a retry too).
  std::vector<std::pair<std::string, std::string>> pairs;
  std::vector<std::string> pool;
  for (const Candidate& c : candidates) pool.push_back(c.name);
  std::vector<std::string> inlets = inlet.empty() ? pool : std::vector<std::string>{inlet};
  std::vector<std::string> outlets = outlet.empty() ? pool : std::vector<std::string>{outlet};
  for (const std::string& a : inlets)
    for (const std::string& b : outlets)
      if (a != b) pairs.push_back({a, b});
  if (pairs.empty())
    throw Error("no inlet/outlet pair: --inlet/--outlet leave no other candidate surface");
  for (size_t i = pairs.size(); i > 1; --i)
    std::swap(pairs[i - 1], pairs[size_t(rng.uniform_int(0, int64_t(i) - 1))]);
  double limit = args.max_speed_ratio;
  auto area_of = [&](const std::string& name) {
    return wall_by_name[name]["area_m2"].get<double>();
  };
  std::map<std::pair<std::string, std::string>, int> cut_cache;
  auto passage = [&](const std::string& a, const std::string& b) {
    auto key = a < b ? std::make_pair(a, b) : std::make_pair(b, a);
    auto it = cut_cache.find(key);
    if (it != cut_cache.end()) return it->second;
    int cut = narrowest_passage_cells(grid, cells_along(grid, cell, wall_by_name[a]),
                                      cells_along(grid, cell, wall_by_name[b]));
    cut_cache[key] = cut;
    return cut;
  };
  // The expected largest opening speed over the inlet speed: inlet area / narrowest passage.
  auto ratio_of = [&](const std::string& a, const std::string& b) {
    int cut = passage(a, b);
    return cut > 0 ? area_of(a) / (cut * cell * height) : std::numeric_limits<double>::infinity();
  };
  size_t chosen = pairs.size(), best = 0, tried = 0;
  double best_ratio = std::numeric_limits<double>::infinity();
  while (tried < pairs.size() && chosen == pairs.size()) {
    double r = ratio_of(pairs[tried].first, pairs[tried].second);
    if (r < best_ratio) best_ratio = r, best = tried;
    if (r <= limit * (1 + 1e-9)) chosen = tried;
    ++tried;
  }
  bool within = chosen < pairs.size();
  if (!within) chosen = best;  // none within the limit: the calmest pair, recorded as such
  inlet = pairs[chosen].first;
  outlet = pairs[chosen].second;
  int cut = passage(inlet, outlet);
  if (cut == 0)
    throw Error((dir / "occupancy.png").string() + ": surfaces " + inlet + " and " + outlet +
                " are not connected through free cells");
  double inlet_area = area_of(inlet);
  DoubleRange speeds = args.inlet_speed;
  double speed = speeds.min == speeds.max ? speeds.min : rng.uniform(speeds.min, speeds.max);
  double flow = args.inlet_flow;
  if (args.air_changes > 0) flow = args.air_changes * result["volume_m3"].get<double>() / 3600.0;
  if (flow > 0) speed = flow / inlet_area;
  double passage_m2 = cut * cell * height;
  Json opening = {{"narrowest_passage_m2", passage_m2},
                  {"narrowest_passage_cells", cut},
                  {"expected_max_speed", speed * inlet_area / passage_m2},
                  {"speed_ratio", inlet_area / passage_m2},
                  {"max_speed_ratio", limit},
                  {"within_limit", within},
                  {"pairs_tried", tried},
                  {"pairs", pairs.size()},
                  {"min_opening_width_m", min_width},
                  {"pool", args.boundary_pool}};

  FoamCaseSpec spec;
  spec.case_dir = dir / "case";
  spec.stl = dir / "flow_volume.stl";
  spec.patches = {"floor", "ceiling"};
  for (const Json& w : result["walls"]) spec.patches.push_back(w["name"].get<std::string>());
  spec.inlet = inlet;
  spec.outlet = outlet;
  spec.inlet_speed = speed;
  set_inlet_turbulence(spec, args.turbulence_intensity, args.length_scale);
  std::string set_by = "--inlet-speed";
  if (args.air_changes > 0)
    set_by = "--air-changes " + format_number(args.air_changes);
  else if (flow > 0)
    set_by = "--inlet-flow " + format_number(flow);
  check_inlet_turbulence(spec, set_by + " (an inlet speed of " + format_number(speed) + " m/s)");
  double b = args.background_cell;
  // The background box starts one background cell outside the volume, on the cell lattice, so
  // refined cells line up with the walls.
  spec.box_min = {-b, -b, -b};
  spec.box_max = {std::ceil(grid.width * cell / b - 1e-9) * b + b,
                  std::ceil(grid.height * cell / b - 1e-9) * b + b,
                  std::ceil(height / b - 1e-9) * b + b};
  spec.background_cell = b;
  double background_cells = (spec.box_max[0] - spec.box_min[0]) / b *
                            ((spec.box_max[1] - spec.box_min[1]) / b) *
                            ((spec.box_max[2] - spec.box_min[2]) / b);
  if (background_cells > 2e7)
    throw Error("--background-cell " + format_number(b) + " m makes a " +
                format_significant(background_cells, 3) +
                "-cell background mesh before any refinement; at most 2e7 (use a larger cell)");
  spec.surface_level = int(args.surface_level);
  spec.floor_level = args.floor_level < 0 ? spec.surface_level : int(args.floor_level);
  spec.cells_between_levels = int(args.cells_between_levels);
  spec.wall_band = args.wall_band;
  if (spec.wall_band > 0) spec.band_stl = dir / "walls.stl";
  spec.location_in_mesh = location_in_mesh(grid, cell, height);
  // The walls lie on multiples of the environment's cell and the floor and ceiling at 0 and the
  // height, and the background box starts on the lattice at -b: where those are whole numbers of
  // refined cells, every surface is a face of the castellated mesh, which is then the flow
  // volume exactly, and snapping only moves points off it (measured: 89 % of the points by up to
  // 3.4 cm, skewness 0.33 -> 0.37; docs/solve.md).
  auto whole = [](double length, double unit) {
    double n = length / unit;
    return std::abs(n - std::round(n)) < 1e-6 && std::round(n) >= 1;
  };
  double wall_cell = b / std::pow(2.0, spec.surface_level);
  double floor_cell = b / std::pow(2.0, spec.floor_level);
  spec.exact_castellation = whole(cell, wall_cell) && whole(height, floor_cell);
  const std::string& snap = args.snap;
  spec.snap = snap == "on" || (snap == "auto" && !spec.exact_castellation);

  Json list = Json::array();
  for (const Candidate& c : candidates) list.push_back({{"name", c.name}, {"area_m2", c.area}});
  Json boundaries = {{"candidates", list},
                     {"inlet", inlet},
                     {"outlet", outlet},
                     {"inlet_speed", speed},
                     {"inlet_area_m2", inlet_area},
                     {"inlet_flow_m3_per_s", speed * inlet_area},
                     {"opening", opening},
                     {"k_inlet", spec.k_inlet},
                     {"epsilon_inlet", spec.epsilon_inlet},
                     {"seed", seed},
                     {"attempt", attempt},
                     {"walls", "every other surface, floor and ceiling"},
                     {"mesh",
                      {{"background_cell_m", b},
                       {"surface_cell_m", wall_cell},
                       {"floor_cell_m", floor_cell},
                       {"wall_band_m", spec.wall_band},
                       {"exact_castellation", spec.exact_castellation},
                       {"snap", spec.snap}}}};
  return {spec, boundaries};
}

namespace {

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  const CaseSettings args = OptionBinding<CaseSettings>::read(o, bind);
  CaseChoice choice = choose_case(dir, o, 0);
  fs::remove_all(dir / "case");
  write_openfoam_case(choice.spec);
  write_json_file(dir / "boundaries.json", choice.boundaries);
  log.info(
      "case/: inlet " + choice.spec.inlet + " at " + format_number(choice.spec.inlet_speed) +
      " m/s, outlet " + choice.spec.outlet + ", " + std::to_string(choice.spec.patches.size()) +
      " surfaces; locationInMesh (" + format_significant(choice.spec.location_in_mesh[0], 4) +
      ", " + format_significant(choice.spec.location_in_mesh[1], 4) + ", " +
      format_significant(choice.spec.location_in_mesh[2], 4) + "); snapping " +
      (choice.spec.snap ? "on" : "off") +
      (!choice.spec.exact_castellation ? ""
       : choice.spec.snap
           ? " (the castellated mesh alone would be the exact flow volume: --snap auto skips it)"
           : " (walls and ceiling on the refined cell lattice: the castellated mesh is exact)"));
  // The pairs a retry takes, in order: the solve stage replays them (issue 16: solve no longer
  // calls into case).
  Json result = choice.boundaries, retries = Json::array();
  for (long long k = 1; k <= args.retry_pairs; ++k) {
    CaseChoice other = choose_case(dir, o, int(k));
    retries.push_back({{"boundaries", other.boundaries}, {"backend_case", other.spec.to_json()}});
  }
  result["retries"] = retries;
  return result;
}

}  // namespace

const Stage& case_stage() {
  static const Stage stage{
      "case",
      "autogdm case: choose inlet and outlet and write a complete OpenFOAM case in case/",
      "dir",
      declare,
      resolve,
      [](const OptionSet& o) {
        std::vector<fs::path> inputs{"flow_volume.stl", "occupancy.png"};
        // The wall band refines around walls.stl, which the case copies into case/.
        if (OptionBinding<CaseSettings>::read(o, bind).wall_band > 0)
          inputs.emplace_back("walls.stl");
        return inputs;
      },
      {"boundaries.json", "case/system/snappyHexMeshDict", "case/system/controlDict", "case/0/U"},
      run};
  return stage;
}

}  // namespace autogdm
