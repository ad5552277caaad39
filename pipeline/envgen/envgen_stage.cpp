#include "envgen_stage.hpp"

#include <cmath>
#include <map>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/occupancy_ops.hpp"
#include "autogdm/pipeline/option_binding.hpp"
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

// Every option of the stage, typed (bound in bind()).
struct EnvgenSettings {
  std::string out{};
  long long seed{};
  std::string preset{};
  Size2 size{};
  double cell{};
  double height{};
  IntRange rooms{};
  double min_room{};
  DoubleRange door_width{};
  DoubleRange wall_fraction{};
  DoubleRange corridor_width{};
  double wall_thickness{};
  IntRange extra_connections{};
  IntRange boxes{};
  DoubleRange box_size{};
  IntRange short_walls{};
  DoubleRange short_wall_length{};
  double min_gap{};
  double min_free_fraction{};
  long long max_attempts{};
  std::string image{};
  long long threshold{};
  bool invert{};
  std::string floor{};
  double scale{};
  double speck_area{};
};

void bind(OptionBinding<EnvgenSettings>& b) {
  b.add({"out", "environment folder to write (created if missing)", std::string(), false, true,
         false},
        &EnvgenSettings::out);
  b.add({"seed", "random seed; the same seed and options give byte-identical files", 1LL},
        &EnvgenSettings::seed, Bounds::any());
  b.add({"preset", "classic, cluttered or office", std::string("classic")},
        &EnvgenSettings::preset);
  b.add({"size", "floor size in metres, WxH", Size2{10, 10}}, &EnvgenSettings::size,
        Bounds::above(0).at_most(1000));
  b.add({"cell", "cell size in metres (1 px of occupancy.png)", 0.1}, &EnvgenSettings::cell,
        Bounds::above(0).at_most(2));
  b.add({"height", "room height in metres (extrusion)", 2.0}, &EnvgenSettings::height,
        Bounds::above(0).at_most(50));
  b.add({"rooms", "number of rooms, N or MIN:MAX (preset default)", IntRange{1, 5}},
        &EnvgenSettings::rooms, Bounds::at_least(1).at_most(100));
  b.add({"min_room", "smallest room side in metres", 2.0}, &EnvgenSettings::min_room,
        Bounds::above(0).at_most(1000));
  b.add({"door_width", "door width range in metres (>= 0.8)", DoubleRange{0.8, 1.2}},
        &EnvgenSettings::door_width, Bounds::at_least(0.8).at_most(100));
  b.add({"wall_fraction",
         "share of each partition wall that stands: 1 = whole walls with a door; below 1 a "
         "spur from one end, the rest open (AutoGDM's look)",
         DoubleRange{1, 1}},
        &EnvgenSettings::wall_fraction, Bounds::above(0).at_most(1));
  b.add({"corridor_width", "office corridor width range in metres (>= 0.8)", DoubleRange{1.2, 1.8}},
        &EnvgenSettings::corridor_width, Bounds::at_least(0.8).at_most(100));
  b.add({"wall_thickness", "wall thickness in metres (a whole number of cells, >= 1)", 0.1},
        &EnvgenSettings::wall_thickness, Bounds::above(0).at_most(2));
  b.add({"extra_connections", "extra doors between rooms beyond a spanning tree", IntRange{0, 2}},
        &EnvgenSettings::extra_connections, Bounds::at_least(0).at_most(100));
  b.add({"boxes", "number of free-standing boxes", IntRange{0, 2}}, &EnvgenSettings::boxes,
        Bounds::at_least(0).at_most(1000));
  b.add({"box_size", "box side range in metres", DoubleRange{0.4, 1.0}}, &EnvgenSettings::box_size,
        Bounds::above(0).at_most(100));
  b.add({"short_walls", "number of free-standing short walls", IntRange{0, 2}},
        &EnvgenSettings::short_walls, Bounds::at_least(0).at_most(1000));
  b.add({"short_wall_length", "short wall length range in metres", DoubleRange{1.0, 2.0}},
        &EnvgenSettings::short_wall_length, Bounds::above(0).at_most(1000));
  b.add({"min_gap", "least free space around an obstacle in metres (>= 0.8)", 0.8},
        &EnvgenSettings::min_gap, Bounds::at_least(0.8).at_most(10));
  b.add({"min_free_fraction", "least fraction of the floor the flow region must cover", 0.4},
        &EnvgenSettings::min_free_fraction, Bounds::at_least(0).at_most(1));
  b.add({"max_attempts", "generator attempts before giving up", 50LL},
        &EnvgenSettings::max_attempts, Bounds::at_least(1).at_most(100000));
  b.add({"image", "import this floor plan (PNG, JPEG, PGM) instead of generating", std::string()},
        &EnvgenSettings::image);
  b.add({"threshold", "image: gray level 0-255 between solid and free; -1 = Otsu", -1LL},
        &EnvgenSettings::threshold, Bounds::at_least(0).at_most(255).or_value(-1));
  b.add({"invert", "image: dark pixels are free (the same as --floor dark)", false},
        &EnvgenSettings::invert);
  b.add({"floor",
         "image: light (free is lighter), dark, or auto (the majority inside the border is "
         "the floor)",
         std::string("auto")},
        &EnvgenSettings::floor);
  b.add({"scale", "image: metres per pixel; 0 = one pixel per cell", 0.0}, &EnvgenSettings::scale,
        Bounds::at_least(0).at_most(100));
  b.add({"speck_area", "image: free or solid islands smaller than this (m^2) are removed", 0.05},
        &EnvgenSettings::speck_area, Bounds::at_least(0).at_most(10000));
}

void declare(OptionSet& o) {
  OptionBinding<EnvgenSettings>::declare(o, bind);
}

void resolve(OptionSet& o) {
  const std::string preset = OptionBinding<EnvgenSettings>::read(o, bind).preset;
  auto it = presets().find(preset);
  if (it == presets().end()) {
    throw Error("--preset '" + preset + "' is unknown; choose classic, cluttered or office");
  }
  for (const auto& [name, value] : it->second.defaults) o.set_preset_default(name, value);
  const EnvgenSettings args = OptionBinding<EnvgenSettings>::read(o, bind);  // with the preset's
  // The raster's size before any work (each later stage holds grids of it in memory).
  const Size2& size = args.size;
  double cells = std::ceil(size.x / args.cell) * std::ceil(size.y / args.cell);
  if (args.image.empty() && cells > 1e8) {
    throw Error("--size " + option_to_text(size) + " at --cell " + format_number(args.cell) +
                " m is " + format_significant(cells, 3) +
                " cells; at most 1e8 fit (a larger --cell, or a smaller floor)");
  }
  if (!args.image.empty()) {
    o.set("image", fs::absolute(args.image).lexically_normal().string(), o.source("image"));
  }
}

LayoutParams layout_params(const OptionSet& o) {
  const EnvgenSettings args = OptionBinding<EnvgenSettings>::read(o, bind);
  LayoutParams p;
  p.layout = presets().at(args.preset).layout;
  p.size = args.size;
  p.cell = args.cell;
  p.wall_thickness = args.wall_thickness;
  p.rooms = args.rooms;
  p.min_room = args.min_room;
  p.door_width = args.door_width;
  p.wall_fraction = args.wall_fraction;
  p.corridor_width = args.corridor_width;
  p.extra_connections = args.extra_connections;
  p.boxes = args.boxes;
  p.box_size = args.box_size;
  p.short_walls = args.short_walls;
  p.short_wall_length = args.short_wall_length;
  p.min_gap = args.min_gap;
  return p;
}

Json generate(const OptionSet& o, Log& log, OccupancyGrid& grid) {
  const EnvgenSettings args = OptionBinding<EnvgenSettings>::read(o, bind);
  LayoutParams params = layout_params(o);
  check_layout_params(params);
  uint64_t seed = uint64_t(args.seed);
  double min_fraction = args.min_free_fraction;
  long long attempts = args.max_attempts;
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
    log.info("preset " + args.preset + ", seed " + std::to_string(seed) + ", attempt " +
             std::to_string(attempt + 1) + ": " + std::to_string(layout.rooms) + " rooms, " +
             std::to_string(layout.doors) + " doors, " + std::to_string(layout.openings) +
             " open walls, " + std::to_string(layout.boxes) + " boxes, " +
             std::to_string(layout.short_walls) + " short walls; flow region " +
             format_number(std::round(fraction * 1000) / 10) + " % of the floor");
    grid = std::move(layout.grid);
    return {{"attempt", attempt + 1},   {"rooms", layout.rooms},
            {"doors", layout.doors},    {"openings", layout.openings},
            {"boxes", layout.boxes},    {"short_walls", layout.short_walls},
            {"pinches_closed", pinches}};
  }
  throw Error("could not generate a " + args.preset + " environment meeting the options in " +
              std::to_string(attempts) + " attempts (last: " + last_problem +
              "); relax --min-free-fraction, --rooms or the obstacle counts");
}

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  const EnvgenSettings args = OptionBinding<EnvgenSettings>::read(o, bind);
  OccupancyGrid grid;
  Json result;
  const std::string& image = args.image;
  double cell = args.cell;
  if (image.empty()) {
    result = generate(o, log, grid);
  } else {
    ImageImportParams params;
    params.image = image;
    params.threshold = int(args.threshold);
    params.invert = args.invert;
    params.scale = args.scale;
    params.floor = args.floor;
    if (o.source("size") != OptionSource::kDefault) {
      params.width_m = args.size.x;
      params.height_m = args.size.y;
    }
    params.cell = cell;
    params.speck_area = args.speck_area;
    ImportedPlan plan = import_floor_plan(params);
    grid = std::move(plan.grid);
    result = plan.report;
    if (result["border_closed"].get<bool>()) {
      log.warn(image + ": free space touched the image border; closed it with a border wall (" +
               std::to_string(result["border_cells_closed"].get<int64_t>()) + " cells)");
    }
    double fraction = double(grid.count_free()) / double(grid.cells.size());
    if (fraction < args.min_free_fraction) {
      // Say why it may be so small: the floor read the wrong way round, or lines and labels
      // cutting the plan into pieces of which only the largest is kept.
      double before = result["free_cells_before_region"].get<double>() / double(grid.cells.size());
      std::string why = image + ": the flow region covers only " + format_significant(fraction, 3) +
                        " of the image, below --min-free-fraction " +
                        format_number(args.min_free_fraction) +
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
  owned.height_m = args.height;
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
        const EnvgenSettings args = OptionBinding<EnvgenSettings>::read(o, bind);
        std::vector<fs::path> inputs;
        if (!args.image.empty()) inputs.emplace_back(args.image);
        return inputs;
      },
      {"occupancy.png"},
      run};
  return stage;
}

}  // namespace autogdm
