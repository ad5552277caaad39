#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "autogdm/formats/field_file.hpp"
#include "sim/vec2.hpp"
#include "sim/wall_map.hpp"

namespace autogdm {

// A horizontal slice of a field at one height, frame by frame: the same values FieldSampler
// gives at that height (trilinear between cell centres), precomputed so the simulator's reads are
// bilinear in a small 2-D array.
class FieldSlice {
 public:
  FieldSlice() = default;
  // components: 1 (gas) or the first two of a wind field's three.
  FieldSlice(const FieldFile& file, double z, int components);

  bool empty() const { return frames_.empty(); }
  size_t frame_count() const { return frames_.size(); }
  const std::vector<double>& times() const { return times_; }
  // Component c at (x, y) in frame k.
  float at(size_t k, double x, double y, int c = 0) const;
  // Hold: the frame at or before t; linear: between the frames around t (clamped at both ends).
  float at_time(double t, bool linear, double x, double y, int c = 0) const;
  // The value of the cell holding (x, y) (clamped to the grid), frame held at or before t.
  float cell_at_time(double t, double x, double y, int c = 0) const;
  // The mean over frames of component 0, nx * ny values.
  std::vector<float> time_average() const;
  int nx() const { return nx_; }
  int ny() const { return ny_; }

 private:
  int nx_ = 0, ny_ = 0, components_ = 1;
  double cell_ = 0.1;
  Vec2 origin_;
  std::vector<double> times_;
  std::vector<std::vector<float>> frames_;  // (j * nx + i) * components + c
};

struct WorldOptions {
  double flight_height = -1;  // metres; < 0: the height of the first gas source
  bool anemometer = true;     // read wind.h5 beside gas.h5 when there is one
  // "cells": walls from the occupancy's cell edges; "lines": the environment's line_walls.csv
  // (an imported Swarmulator environment's own segments); "auto": lines when there are some.
  std::string walls = "auto";
};

struct Spawn {
  Vec2 position;
  double heading = 0;  // the constant yaw, radians (counter-clockwise from +x)
};

// One environment as the simulator sees it: the walls at flight height, the gas (and wind) at
// that height, the source, the free region connected to it and the shortest-path distances to it.
struct World {
  std::string name;  // the environment folder's name
  std::filesystem::path gas_path;
  std::string gas_sha256;
  std::string gas_name;  // gas.h5's gas (ethanol, ...), for the sensors characterised per gas
  double flight_height = 0;
  Vec2 source;
  double source_z = 0;
  int nx = 0, ny = 0;
  double cell = 0.1;
  Vec2 origin;
  std::vector<uint8_t> solid;          // flight-height slice, j * nx + i
  std::vector<uint8_t> region;         // 1 where a cell is free and connected to the source's
  std::vector<double> path_to_source;  // metres along free cells (8-connected), -1 unreachable
  WallMap walls;
  bool line_walls = false;             // walls are line_walls.csv's segments, not cell edges
  Vec2 arena_min, arena_max;           // the walls' bounding box (the grid's extent for cell walls)
  std::vector<Spawn> env_spawns;       // spawns.json's fixed spawns (Swarmulator's spawn_pnts.txt)
  std::vector<Vec2> spawn_candidates;  // spawns.json's free points (Swarmulator's free_pnts.txt)
  FieldSlice gas;
  FieldSlice wind;  // empty without an anemometer
  double gas_end = 0;

  bool in_region(Vec2 p) const;
  // Shortest feasible path length from p to the source, or -1.
  double shortest_path(Vec2 p) const;
  Vec2 cell_centre(int i, int j) const { return origin + Vec2{(i + 0.5) * cell, (j + 0.5) * cell}; }
};

// Swarmulator's onSegment tolerance (sw/math/auxiliary.h), used for line walls.
inline constexpr double kSwarmulatorMargin = 0.05;

// line_walls.csv: a header "x0_m,y0_m,x1_m,y1_m", then one axis-aligned segment a line.
std::vector<WallSegment> read_line_walls(const std::filesystem::path& path);
// spawns.json: {"spawns": [{"x": m, "y": m, "heading_rad": yaw counter-clockwise from +x}, ...],
// "candidates": [[x, y], ...] (optional: points to draw spawns from)}.
void read_spawns(const std::filesystem::path& path, std::vector<Spawn>& spawns,
                 std::vector<Vec2>& candidates);

// Loads an environment folder holding gas.h5 (and optionally wind.h5), or a gas.h5 file.
World load_world(const std::filesystem::path& path, const WorldOptions& options);

}  // namespace autogdm
