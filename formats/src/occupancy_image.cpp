#include "autogdm/formats/occupancy_image.hpp"

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/image_probe.hpp"

namespace autogdm {

int64_t OccupancyGrid::count_free() const {
  return std::count_if(cells.begin(), cells.end(), [](uint8_t v) { return v != 0; });
}

std::string encode_occupancy_png(const OccupancyGrid& grid) {
  cv::Mat image(grid.height, grid.width, CV_8UC1);
  for (int y = 0; y < grid.height; ++y) {
    uint8_t* row = image.ptr<uint8_t>(grid.height - 1 - y);
    for (int x = 0; x < grid.width; ++x) row[x] = grid.at(x, y) ? 255 : 0;
  }
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 6})) {
    throw Error("cannot encode occupancy PNG");
  }
  return std::string(bytes.begin(), bytes.end());
}

OccupancyGrid read_occupancy_png(const std::filesystem::path& path) {
  ImageHeader header = probe_image(path);
  if (header.format != "PNG") {
    throw Error(path.string() + ": occupancy map must be a PNG, this is a " + header.format +
                " (import other images with autogdm envgen --image)");
  }
  std::string bytes = read_file_bytes(path);
  cv::Mat raw = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data()),
                             cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  if (raw.empty()) throw Error(path.string() + ": PNG is corrupt or truncated (cannot decode it)");
  cv::Mat gray;
  if (raw.depth() == CV_16U) {
    raw.convertTo(gray, CV_8U, 1.0 / 257.0);
  } else {
    gray = raw;
  }
  OccupancyGrid grid(gray.cols, gray.rows, 0);
  for (int r = 0; r < gray.rows; ++r) {
    const uint8_t* row = gray.ptr<uint8_t>(r);
    for (int x = 0; x < gray.cols; ++x) grid.at(x, gray.rows - 1 - r) = row[x] >= 128 ? 1 : 0;
  }
  return grid;
}

}  // namespace autogdm
