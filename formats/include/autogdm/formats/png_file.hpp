#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace autogdm {

// Encodes a BGR or gray image as PNG and writes it atomically, creating the folder; throws naming
// the file when encoding fails.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace autogdm
