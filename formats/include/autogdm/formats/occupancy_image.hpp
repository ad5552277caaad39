#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace autogdm {

// A 2-D occupancy raster, one value per cell: 1 = free, 0 = solid. Indexed (x, y) with y up, so
// cell (x, y) covers [x, x+1] x [y, y+1] in cell units from the origin at the lower-left corner.
// In occupancy.png, image row 0 is the top (largest y); free is white (255), solid black (0).
struct OccupancyGrid {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> cells;

  OccupancyGrid() = default;
  OccupancyGrid(int w, int h, uint8_t fill) : width(w), height(h), cells(size_t(w) * h, fill) {}

  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  uint8_t at(int x, int y) const { return cells[size_t(y) * width + x]; }
  uint8_t& at(int x, int y) { return cells[size_t(y) * width + x]; }
  // Outside the raster counts as solid.
  bool is_free(int x, int y) const { return inside(x, y) && at(x, y) != 0; }
  int64_t count_free() const;
  bool operator==(const OccupancyGrid&) const = default;
};

// 8-bit grayscale PNG; deterministic bytes for equal grids.
std::string encode_occupancy_png(const OccupancyGrid& grid);
// Reads an occupancy PNG: gray, gray+alpha, RGB or RGBA, 8 or 16 bit; a pixel is free when its
// gray value is at least half of full scale. Throws naming the file if it is not a readable PNG.
OccupancyGrid read_occupancy_png(const std::filesystem::path& path);

}  // namespace autogdm
