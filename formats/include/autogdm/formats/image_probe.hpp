#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace autogdm {

// Limits on images we decode. Checked from the file header before any pixel is decoded, so a
// hostile or huge file is refused without allocating for it.
inline constexpr int64_t kMaxImageSide = 20000;
inline constexpr int64_t kMaxImagePixels = 100'000'000;

struct ImageHeader {
  std::string format;  // "PNG", "JPEG", "PGM" or "PPM"
  int64_t width = 0;
  int64_t height = 0;
};

// Reads only the header. Throws autogdm::Error naming the file when it is missing, not one of the
// supported formats, truncated before its size, or larger than the limits above.
ImageHeader probe_image(const std::filesystem::path& path);

}  // namespace autogdm
