#include "autogdm/formats/png_file.hpp"

#include <opencv2/imgcodecs.hpp>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"

namespace autogdm {

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes))
    throw Error(path.string() + ": cannot encode PNG");
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace autogdm
