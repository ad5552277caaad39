#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace autogdm {

// An AutoGDM / Swarmulator environment folder as the Sniffy Bug paper's simulator reads it
// (Duisterhof/sniffybug-swarmulator: sw/simulation/environment.cpp, sw/math/auxiliary.h,
// sw/simulation/main.cpp):
//  - walls.txt: one wall segment a line, "x0 y0 x1 y1" in metres (AutoGDM draws thick walls as
//    parallel lines 0.1 m apart); their bounding box is the arena (x_min .. y_max);
//  - gas_data.bin: the simulator's cereal binary of its Gasdata (num_it, bmp_header_size,
//    source_location, env_min, env_max, cell_sizes, numcells, gas_data[frame][x][y] in
//    1e-3 ppm at GADEN's z index 0, max_gas), read instead of the frames when present;
//  - gas_simulations/iteration_N: GADEN result frames, zlib-compressed text (a header, then
//    "cell_x cell_y cell_z gas[1e-3 ppm] u v w [1e-3 m/s]"), one per second;
//  - spawn_pnts.txt ("x y" a line, in the walls' frame) and headings.txt (compass headings,
//    radians clockwise from +y): agent k starts at point k with heading k.
// Where the gas grid lies (--gas-grid): the data carries its own geometry (GADEN's env_min,
// cell sizes and cell counts, in gas_data.bin and in every frame's header), and the code anchors
// cell 0 and the source at the walls' lower-left corner (x_min, y_min; the source is
// source_location + (x_min, y_min)). "data" (the default) keeps the data's square cells from that
// corner: numcells x cell_size metres, which may reach one cell past walls that lack an outer line
// (5 of the 10 published complex environments have walls 9.9 m across over a 10 m grid; the cells
// past the walls are solid). "swarmulator" reproduces the code's lookup,
// (x - x_min) / (x_max - x_min) * numcells, which stretches the grid over the walls' box: each
// cell of the data's size takes the value the code reads at its centre. Walls and data more than
// one cell apart are refused.
struct SwarmulatorGas {
  std::array<double, 3> source{};     // in the gas data's frame (add the walls' lower-left corner)
  std::array<double, 3> env_min{};    // the data's own origin (GADEN's env_min)
  std::array<double, 2> cell_size{};  // the data's cell edge along x and y, metres
  int nx = 0, ny = 0;
  std::vector<std::vector<int>> frames;  // frame -> nx * ny values (j * nx + i), 1e-3 ppm
  std::vector<std::vector<std::array<int, 2>>> wind;  // frame -> u, v per cell, 1e-3 m/s
  std::string gas_name = "ethanol";
};

// Reads gas_data.bin (cereal binary, little endian). Throws naming the file and what is wrong.
SwarmulatorGas read_swarmulator_gas_bin(const std::filesystem::path& path);
// Reads gas_simulations/iteration_0, 1, ... (stops at the first missing one); wind included.
SwarmulatorGas read_swarmulator_iterations(const std::filesystem::path& folder);

struct ImportReport {
  int frames = 0, nx = 0, ny = 0, wall_segments = 0, spawns = 0, solid_cells = 0;
  double cell = 0;
  std::string gas_grid;      // "data" or "swarmulator"
  double walls_short_m = 0;  // how far the walls' box falls short of the data's grid, largest axis
  bool wind = false;
  std::string gas_from;
};

// Writes an autogdm environment folder `out` (occupancy.png, line_walls.csv, spawns.json,
// gas.h5, wind.h5 when the frames carry wind, env.json) from `source`. Everything is written into
// a temporary sibling and renamed onto `out` at the end: bad input leaves nothing behind. An
// existing `out` is an error unless `force`.
ImportReport import_swarmulator(const std::filesystem::path& source,
                                const std::filesystem::path& out, bool force,
                                const std::string& gas_grid = "data");

}  // namespace autogdm
