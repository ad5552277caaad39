#include "envgen_stage.hpp"

#include <cmath>
#include <map>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/occupancy_ops.hpp"
#include "image_import.hpp"
#include "layout_generator.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

struct Preset {
  std::string layout;
  std::map<std::string, OptionValue> defaults;
};

const std::map<std::string, Preset>& presets() {
  static const std::map<std::string, Preset> table = {
      // AutoGDM's look: a square arena cut into 1-5 rooms with openings, a few obstacles.
      {"classic",
       {"rooms",
        {{"rooms", IntRange{1, 5}},
         {"wall_fraction", DoubleRange{0.2, 0.6}},
         {"boxes", IntRange{0, 2}},
         {"short_walls", IntRange{0, 2}},
         {"extra_connections", IntRange{0, 2}}}}},
      // One open hall with many boxes and short free-standing walls.
      {"cluttered",
       {"rooms",
        {{"rooms", IntRange{1, 1}},
         {"boxes", IntRange{8, 16}},
         {"box_size", DoubleRange{0.3, 1.2}},
         {"short_walls", IntRange{3, 8}},
         {"short_wall_length", DoubleRange{0.8, 2.5}},
         {"extra_connections", IntRange{0, 0}}}}},
      // A corridor with rooms on both sides, each with a door.
      {"office",
       {"office",
        {{"rooms", IntRange{4, 8}},
         {"door_width", DoubleRange{0.8, 1.0}},
         {"boxes", IntRange{0, 3}},
         {"short_walls", IntRange{0, 0}},
         {"extra_connections", IntRange{0, 2}}}}},
  };
  return table;
}

void declare(OptionSet& o) {
  o.declare({"out", "environment folder to write (created if missing)", std::string(), false, true,
             false});
  o.declare({"seed", "random seed; the same seed and options give byte-identical files", 1LL},
            Bounds::any());
  o.declare({"preset", "classic, cluttered or office", std::string("classic")});
  o.declare({"size", "floor size in metres, WxH", Size2{10, 10}}, Bounds::above(0).at_most(1000));
  o.declare({"cell", "cell size in metres (1 px of occupancy.png)", 0.1},
            Bounds::above(0).at_most(2));
  o.declare({"height", "room height in metres (extrusion)", 2.0}, Bounds::above(0).at_most(50));
  o.declare({"rooms", "number of rooms, N or MIN:MAX (preset default)", IntRange{1, 5}},
            Bounds::at_least(1).at_most(100));
  o.declare({"min_room", "smallest room side in metres", 2.0}, Bounds::above(0).at_most(1000));
  o.declare({"door_width", "door width range in metres (>= 0.8)", DoubleRange{0.8, 1.2}},
            Bounds::at_least(0.8).at_most(100));
  o.declare({"wall_fraction",
             "share of each partition wall that stands: 1 = whole walls with a door; below 1 a "
             "spur from one end, the rest open (AutoGDM's look)",
             DoubleRange{1, 1}},
            Bounds::above(0).at_most(1));
  o.declare(
      {"corridor_width", "office corridor width range in metres (>= 0.8)", DoubleRange{1.2, 1.8}},
      Bounds::at_least(0.8).at_most(100));
  o.declare({"wall_thickness", "wall thickness in metres (a whole number of cells, >= 1)", 0.1},
            Bounds::above(0).at_most(2));
  o.declare(
      {"extra_connections", "extra doors between rooms beyond a spanning tree", IntRange{0, 2}},
      Bounds::at_least(0).at_most(100));
  o.declare({"boxes", "number of free-standing boxes", IntRange{0, 2}},
            Bounds::at_least(0).at_most(1000));
  o.declare({"box_size", "box side range in metres", DoubleRange{0.4, 1.0}},
            Bounds::above(0).at_most(100));
  o.declare({"short_walls", "number of free-standing short walls", IntRange{0, 2}},
            Bounds::at_least(0).at_most(1000));
  o.declare({"short_wall_length", "short wall length range in metres", DoubleRange{1.0, 2.0}},
            Bounds::above(0).at_most(1000));
  o.declare({"min_gap", "least free space around an obstacle in metres (>= 0.8)", 0.8},
            Bounds::at_least(0.8).at_most(10));
  o.declare({"min_free_fraction", "least fraction of the floor the flow region must cover", 0.4},
            Bounds::at_least(0).at_most(1));
  o.declare({"max_attempts", "generator attempts before giving up", 50LL},
            Bounds::at_least(1).at_most(100000));
  o.declare(
      {"image", "import this floor plan (PNG, JPEG, PGM) instead of generating", std::string()});
  o.declare({"threshold", "image: gray level 0-255 between solid and free; -1 = Otsu", -1LL},
            Bounds::at_least(0).at_most(255).or_value(-1));
  o.declare({"invert", "image: dark pixels are free (the same as --floor dark)", false});
  o.declare({"floor",
             "image: light (free is lighter), dark, or auto (the majority inside the border is "
             "the floor)",
             std::string("auto")});
  o.declare({"scale", "image: metres per pixel; 0 = one pixel per cell", 0.0},
            Bounds::at_least(0).at_most(100));
  o.declare(
      {"speck_area", "image: free or solid islands smaller than this (m^2) are removed", 0.05},
      Bounds::at_least(0).at_most(10000));
}

void resolve(OptionSet& o) {
  const std::string& preset = o.get<std::string>("preset");
  auto it = presets().find(preset);
  if (it == presets().end()) {
    throw Error("--preset '" + preset + "' is unknown; choose classic, cluttered or office");
  }
  for (const auto& [name, value] : it->second.defaults) o.set_preset_default(name, value);
  // The raster's size before any work (each later stage holds grids of it in memory).
  const Size2& size = o.get<Size2>("size");
  double cells =
      std::ceil(size.x / o.get<double>("cell")) * std::ceil(size.y / o.get<double>("cell"));
  if (o.get<std::string>("image").empty() && cells > 1e8) {
    throw Error("--size " + option_to_text(size) + " at --cell " +
                format_number(o.get<double>("cell")) + " m is " + format_significant(cells, 3) +
                " cells; at most 1e8 fit (a larger --cell, or a smaller floor)");
  }
  if (!o.get<std::string>("image").empty()) {
    o.set("image", fs::absolute(o.get<std::string>("image")).lexically_normal().string(),
          o.source("image"));
  }
}

LayoutParams layout_params(const OptionSet& o) {
  LayoutParams p;
  p.layout = presets().at(o.get<std::string>("preset")).layout;
  p.size = o.get<Size2>("size");
  p.cell = o.get<double>("cell");
  p.wall_thickness = o.get<double>("wall_thickness");
  p.rooms = o.get<IntRange>("rooms");
  p.min_room = o.get<double>("min_room");
  p.door_width = o.get<DoubleRange>("door_width");
  p.wall_fraction = o.get<DoubleRange>("wall_fraction");
  p.corridor_width = o.get<DoubleRange>("corridor_width");
  p.extra_connections = o.get<IntRange>("extra_connections");
  p.boxes = o.get<IntRange>("boxes");
  p.box_size = o.get<DoubleRange>("box_size");
  p.short_walls = o.get<IntRange>("short_walls");
  p.short_wall_length = o.get<DoubleRange>("short_wall_length");
  p.min_gap = o.get<double>("min_gap");
  return p;
}

Json generate(const OptionSet& o, Log& log, OccupancyGrid& grid) {
  LayoutParams params = layout_params(o);
  check_layout_params(params);
  uint64_t seed = uint64_t(o.get<long long>("seed"));
  double min_fraction = o.get<double>("min_free_fraction");
  long long attempts = o.get<long long>("max_attempts");
  std::string last_problem;
  for (long long attempt = 0; attempt < attempts; ++attempt) {
    Rng rng(mix_seed(seed, uint64_t(attempt)));
    Layout layout;
    std::string why;
    if (!generate_layout(params, rng, layout, why)) {
      last_problem = why;
      continue;
    }
    int64_t pinches = close_pinches(layout.grid);
    double fraction = double(layout.grid.count_free()) / double(layout.grid.cells.size());
    if (fraction < min_fraction) {
      last_problem = "the flow region covered " + format_number(fraction) + " of the floor";
      continue;
    }
    log.info("preset " + o.get<std::string>("preset") + ", seed " + std::to_string(seed) +
             ", attempt " + std::to_string(attempt + 1) + ": " + std::to_string(layout.rooms) +
             " rooms, " + std::to_string(layout.doors) + " doors, " +
             std::to_string(layout.openings) + " open walls, " + std::to_string(layout.boxes) +
             " boxes, " + std::to_string(layout.short_walls) + " short walls; flow region " +
             format_number(std::round(fraction * 1000) / 10) + " % of the floor");
    grid = std::move(layout.grid);
    return {{"attempt", attempt + 1},   {"rooms", layout.rooms},
            {"doors", layout.doors},    {"openings", layout.openings},
            {"boxes", layout.boxes},    {"short_walls", layout.short_walls},
            {"pinches_closed", pinches}};
  }
  throw Error("could not generate a " + o.get<std::string>("preset") +
              " environment meeting the options in " + std::to_string(attempts) +
              " attempts (last: " + last_problem +
              "); relax --min-free-fraction, --rooms or the obstacle counts");
}

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  OccupancyGrid grid;
  Json result;
  const std::string& image = o.get<std::string>("image");
  double cell = o.get<double>("cell");
  if (image.empty()) {
    result = generate(o, log, grid);
  } else {
    ImageImportParams params;
    params.image = image;
    params.threshold = int(o.get<long long>("threshold"));
    params.invert = o.get<bool>("invert");
    params.scale = o.get<double>("scale");
    params.floor = o.get<std::string>("floor");
    if (o.source("size") != OptionSource::kDefault) {
      params.width_m = o.get<Size2>("size").x;
      params.height_m = o.get<Size2>("size").y;
    }
    params.cell = cell;
    params.speck_area = o.get<double>("speck_area");
    ImportedPlan plan = import_floor_plan(params);
    grid = std::move(plan.grid);
    result = plan.report;
    if (result["border_closed"].get<bool>()) {
      log.warn(image + ": free space touched the image border; closed it with a border wall (" +
               std::to_string(result["border_cells_closed"].get<int64_t>()) + " cells)");
    }
    double fraction = double(grid.count_free()) / double(grid.cells.size());
    if (fraction < o.get<double>("min_free_fraction")) {
      // Say why it may be so small: the floor read the wrong way round, or lines and labels
      // cutting the plan into pieces of which only the largest is kept.
      double before = result["free_cells_before_region"].get<double>() / double(grid.cells.size());
      std::string why = image + ": the flow region covers only " + format_significant(fraction, 3) +
                        " of the image, below --min-free-fraction " +
                        format_number(o.get<double>("min_free_fraction")) +
                        " (free pixels: " + format_significant(before, 3) + ", in " +
                        std::to_string(result["free_components"].get<int>()) + " pieces)";
      if (result["floor"] == "light")
        why += "; if the plan's floor is dark (light lines on dark ground), give --floor dark";
      else
        why += "; if the plan's floor is light, give --floor light";
      if (before > 1.5 * fraction)
        why +=
            "; most free pixels lie outside the largest connected region: lines, text labels "
            "or a scale bar cut the plan apart (erase them, or a larger --speck-area removes "
            "small ones)";
      log.warn(why);
    }
    log.info("imported " + image + " (" + result["image"]["format"].get<std::string>() +
             ", threshold " + format_number(result["threshold"].get<double>()) + ", " +
             result["floor"].get<std::string>() + " floor (" +
             result["floor_from"].get<std::string>() + "), " +
             format_number(result["scale_m_per_px"].get<double>()) + " m/px from " +
             result["scale_from"].get<std::string>() + ") as " + std::to_string(grid.width) +
             " x " + std::to_string(grid.height) + " cells");
  }
  int64_t free_cells = grid.count_free();
  result["free_cells"] = free_cells;
  result["free_fraction"] = double(free_cells) / double(grid.cells.size());
  result["free_area_m2"] = double(free_cells) * cell * cell;
  EnvironmentGrid owned;  // envgen owns the grid (autogdm/pipeline/environment.hpp)
  owned.cell = cell;
  owned.width = grid.width;
  owned.height = grid.height;
  owned.height_m = o.get<double>("height");
  result["grid"] = owned.to_json();
  write_file_atomic(dir / "occupancy.png", encode_occupancy_png(grid));
  log.info("wrote " + (dir / "occupancy.png").string());
  return result;
}

}  // namespace

const Stage& envgen_stage() {
  static const Stage stage{
      "envgen",
      "autogdm envgen: generate an indoor environment (or import a floor plan) as occupancy.png + "
      "env.json",
      "out",
      declare,
      resolve,
      [](const OptionSet& o) {
        std::vector<fs::path> inputs;
        if (!o.get<std::string>("image").empty()) inputs.emplace_back(o.get<std::string>("image"));
        return inputs;
      },
      {"occupancy.png"},
      run};
  return stage;
}

}  // namespace autogdm
