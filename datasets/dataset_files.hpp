#pragma once

// What the dataset's files share (not installed, not for other modules): the build folder's
// layout.

#include <filesystem>
#include <string>

namespace autogdm {

inline constexpr const char* kPlanFile = "dataset.json";
inline constexpr const char* kManifestFile = "manifest.json";

inline std::filesystem::path status_path(const std::filesystem::path& dir,
                                         const std::string& name) {
  return dir / ".build" / (name + ".json");
}
inline std::filesystem::path thumbnail_path(const std::filesystem::path& dir,
                                            const std::string& name) {
  return dir / ".build" / (name + ".png");
}

}  // namespace autogdm
