#pragma once

// The benchmark's public view of an environment's mean plume, for the dataset card and for
// anyone who wants the picture the bench report draws. Other modules include only the headers
// under benchmark/include.

#include <array>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

namespace autogdm {

// The gas time-averaged over every frame in the plane of the first source (the benchmark's
// flight height), as `autogdm bench` sees it.
struct MeanPlume {
  int nx = 0, ny = 0;
  std::vector<uint8_t> solid;  // j * nx + i
  std::vector<float> mean;     // ppm
  double top = 0;              // the largest mean over free cells
  std::array<double, 3> source{};
};

// Reads ENV_DIR/gas.h5 (throws Error naming the file when it cannot be used).
MeanPlume mean_plume(const std::filesystem::path& env_dir);

// One pixel per cell, north up: free space white, the mean on a log scale (log1p(v)/log1p(top))
// from white to red, walls in grey `wall_grey`.
cv::Mat plume_picture(int nx, int ny, const std::vector<uint8_t>& solid,
                      const std::vector<float>& mean, uint8_t wall_grey);

}  // namespace autogdm
