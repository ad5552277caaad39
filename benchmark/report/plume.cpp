#include "autogdm/benchmark/plume.hpp"

#include <algorithm>
#include <cmath>

#include "sim/world.hpp"

namespace autogdm {

MeanPlume mean_plume(const std::filesystem::path& env_dir) {
  World w = load_world(env_dir, {-1, false});
  MeanPlume p;
  p.nx = w.nx;
  p.ny = w.ny;
  p.solid = w.solid;
  p.mean = w.gas.time_average();
  for (size_t n = 0; n < p.mean.size(); ++n)
    if (!p.solid[n]) p.top = std::max(p.top, double(p.mean[n]));
  p.source = {w.source.x, w.source.y, w.source_z};
  return p;
}

cv::Mat plume_picture(int nx, int ny, const std::vector<uint8_t>& solid,
                      const std::vector<float>& mean, uint8_t wall_grey) {
  double top = 0;
  for (size_t n = 0; n < mean.size(); ++n)
    if (!solid[n]) top = std::max(top, double(mean[n]));
  cv::Mat colour(ny, nx, CV_8UC3);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      size_t n = size_t(j) * nx + i;
      double v = std::max(0.0, double(mean[n]));
      double u = top > 0 ? std::clamp(std::log1p(v) / std::log1p(top), 0.0, 1.0) : 0;
      cv::Vec3b c(uint8_t(255 * (1 - u)), uint8_t(255 * (1 - 0.75 * u)), 255);
      if (solid[n]) c = cv::Vec3b(wall_grey, wall_grey, wall_grey);
      colour.at<cv::Vec3b>(ny - 1 - j, i) = c;
    }
  }
  return colour;
}

}  // namespace autogdm
