#include "stl_stage.hpp"

#include <cmath>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/stl_file.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/occupancy_ops.hpp"
#include "autogdm/pipeline/option_binding.hpp"

namespace autogdm {
namespace fs = std::filesystem;

FlowVolume build_flow_volume(OccupancyGrid grid, double cell, double height,
                             const std::string& what) {
  FlowVolume out;
  if (grid.count_free() == 0) throw Error(what + ": has no free cells");
  out.border_cells_closed = close_border(grid);
  RegionStats stats = keep_largest_free_region(grid);
  if (stats.region_cells == 0)
    throw Error(what + ": no free cells are left inside the border wall");
  out.dropped_components = stats.components - 1;
  out.pinches_closed = close_pinches(grid);
  out.region = grid;

  std::vector<BoundaryLoop> loops = trace_boundary_loops(grid);
  for (const BoundaryLoop& loop : loops) out.holes += twice_signed_area(loop) < 0;
  out.volume = extrude_region(loops, cell, height);
  double area = double(grid.count_free()) * cell * cell;
  out.volume_report = check_closed_mesh(out.volume.model, what + " flow volume", area * height);
  if (out.volume_report.components != 1) {
    throw Error(what + " flow volume: has " + std::to_string(out.volume_report.components) +
                " separate parts, expected one");
  }

  OccupancyGrid solid = grid;
  for (uint8_t& value : solid.cells) value = value ? 0 : 1;
  std::vector<BoundaryLoop> solid_loops = trace_boundary_loops(solid);
  out.solids = extrude_region(solid_loops, cell, height, true, "walls");
  double solid_area = double(solid.count_free()) * cell * cell;
  out.solids_report = check_closed_mesh(out.solids.model, what + " walls", solid_area * height);
  return out;
}

namespace {

struct StlSettings {
  std::string dir;
  bool binary = false;
  double cell = 0, height = 0;  // 0: envgen's
};

void bind(OptionBinding<StlSettings>& b) {
  b.add({"dir", "environment folder holding occupancy.png", std::string(), true, true, false},
        &StlSettings::dir);
  b.add({"binary",
         "write binary STL through assimp (loses the solid names: the case stage refuses it; "
         "for other tools)",
         false},
        &StlSettings::binary);
  b.add({"cell", "cell size in metres; 0 = from env.json (given, it must match it)", 0.0},
        &StlSettings::cell, Bounds::at_least(0).at_most(2));
  b.add({"height", "extrusion height in metres; 0 = from env.json (given, it must match)", 0.0},
        &StlSettings::height, Bounds::at_least(0).at_most(50));
}

void declare(OptionSet& o) {
  OptionBinding<StlSettings>::declare(o, bind);
}

void resolve(OptionSet&) {}  // the bounds say it all

// The grid's cell and height belong to envgen (occupancy.png's pixels are its cells): taken from
// its record; given on the command line they must agree with it (without a record they stand).
double from_env(const EnvironmentRecord& env, double given, const std::string& option) {
  if (!env.grid()) {
    if (given > 0) return given;
    throw Error(env.file().string() + ": no envgen record to take the " + option +
                " from; run autogdm envgen first or pass --" + option);
  }
  double owned = option == "cell" ? env.grid()->cell : env.grid()->height_m;
  return env.owned_value(given, owned, option, "envgen",
                         "envgen owns the grid: occupancy.png's pixels are its cells");
}

Json to_json(const LatticePoint& p, double cell) {
  return Json::array({lattice_to_metres(p.x, cell), lattice_to_metres(p.y, cell)});
}

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  fs::path occupancy = dir / "occupancy.png";
  OccupancyGrid grid = read_occupancy_png(occupancy);
  StlSettings settings = OptionBinding<StlSettings>::read(o, bind);
  EnvironmentRecord env = EnvironmentRecord::read(dir);
  double cell = from_env(env, settings.cell, "cell");
  double height = from_env(env, settings.height, "height");
  FlowVolume flow = build_flow_volume(grid, cell, height, occupancy.string());
  if (flow.border_cells_closed > 0) {
    log.warn(occupancy.string() + ": free cells touched the image border; closed them with a wall");
  }
  if (flow.dropped_components > 0) {
    log.warn(occupancy.string() + ": " + std::to_string(flow.dropped_components) +
             " free regions apart from the largest are treated as solid");
  }
  if (flow.pinches_closed > 0) {
    log.warn(occupancy.string() + ": closed " + std::to_string(flow.pinches_closed) +
             " cells where free cells met only at a corner");
  }
  if (settings.binary) {
    write_binary_stl(dir / "flow_volume.stl", flow.volume.model);
    write_binary_stl(dir / "walls.stl", flow.solids.model);
  } else {
    write_ascii_stl(dir / "flow_volume.stl", flow.volume.model);
    write_ascii_stl(dir / "walls.stl", flow.solids.model);
  }
  log.info("flow_volume.stl: " + std::to_string(flow.volume_report.triangles) + " triangles, " +
           std::to_string(flow.volume.walls.size()) + " wall segments, " +
           std::to_string(flow.holes) + " holes, " +
           format_significant(flow.volume_report.volume, 6) + " m^3; walls.stl: " +
           std::to_string(flow.solids_report.triangles) + " triangles; closed, manifold, outward");

  Json walls = Json::array();
  for (const WallSegment& w : flow.volume.walls) {
    // Walls run along the axes: the length is a whole number of cells.
    double length =
        lattice_to_metres(std::abs(w.to.x - w.from.x) + std::abs(w.to.y - w.from.y), cell);
    // Outward normal: to the right of from -> to.
    double nx = double(w.to.y - w.from.y), ny = -double(w.to.x - w.from.x);
    double norm = std::hypot(nx, ny);
    walls.push_back({{"name", w.name},
                     {"from", to_json(w.from, cell)},
                     {"to", to_json(w.to, cell)},
                     {"length_m", length},
                     {"area_m2", length * height},
                     {"outward_normal", {nx / norm + 0.0, ny / norm + 0.0, 0.0}}});
  }
  return {{"format", settings.binary ? "binary" : "ascii"},
          {"triangles", flow.volume_report.triangles},
          {"vertices", flow.volume_report.vertices},
          {"volume_m3", flow.volume_report.volume},
          {"surface_m2", flow.volume_report.area},
          {"holes", flow.holes},
          {"wall_segments", walls.size()},
          {"walls", walls},
          {"walls_stl_triangles", flow.solids_report.triangles},
          {"pinches_closed", flow.pinches_closed},
          {"border_cells_closed", flow.border_cells_closed}};
}

}  // namespace

const Stage& stl_stage() {
  static const Stage stage{"stl",
                           "autogdm stl: triangulate the flow volume of occupancy.png into "
                           "flow_volume.stl and walls.stl",
                           "dir",
                           declare,
                           resolve,
                           [](const OptionSet&) { return std::vector<fs::path>{"occupancy.png"}; },
                           {"flow_volume.stl", "walls.stl"},
                           run};
  return stage;
}

}  // namespace autogdm
