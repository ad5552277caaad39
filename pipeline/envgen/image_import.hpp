#pragma once

#include <filesystem>
#include <string>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/occupancy_image.hpp"

namespace autogdm {

struct ImageImportParams {
  std::filesystem::path image;
  int threshold = -1;   // gray level 0..255 separating solid from free; -1: Otsu's method
  bool invert = false;  // dark pixels are free (the same as floor = "dark")
  // "light" (free is lighter than the threshold), "dark", or "auto": the majority of the pixels
  // inside the image's border (its outer 5 % left out) is the floor, when both classes occur.
  std::string floor = "auto";
  // Metres the image spans (0: unknown); gives the scale when `scale` is 0.
  double width_m = 0, height_m = 0;
  double scale = 0;          // metres per pixel; 0: one pixel is one cell
  double cell = 0.1;         // metres per output cell
  double speck_area = 0.05;  // square metres; smaller free or solid islands are removed
};

struct ImportedPlan {
  OccupancyGrid grid;  // normalised: largest free region only, closed border, no pinches
  Json report;         // what was done, for env.json and the person
};

// Reads a PNG, JPEG or PGM floor plan (gray, RGB or RGBA; transparent pixels count as free),
// thresholds it, rescales it to the cell size, removes specks, closes a free border, keeps the
// largest free region. Throws naming the file for unreadable images and images with no free space.
ImportedPlan import_floor_plan(const ImageImportParams& params);

}  // namespace autogdm
