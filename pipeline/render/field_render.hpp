#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "autogdm/formats/field_file.hpp"

namespace autogdm {

struct RenderOptions {
  std::filesystem::path out;
  double z = -1;              // slice height in metres; < 0: the source height, else mid-height
  std::vector<double> times;  // seconds; empty: six frames spread over the run
  int scale = 0;              // pixels per cell; 0: about 600 px across
  double max_value = 0;       // top of the colour scale; 0: the largest value shown
  bool log_scale = false;
  bool video = false;
  double fps = 10;
};

// Writes PNGs (and optionally an MJPG AVI) of a gas or wind file into options.out; returns the
// paths written. Gas: one heat map per chosen time, the time average and a contact sheet, with
// walls, outlets and sources drawn. Wind: speed with quiver arrows at the last frame.
std::vector<std::filesystem::path> render_field(const FieldFile& file,
                                                const RenderOptions& options);

}  // namespace autogdm
