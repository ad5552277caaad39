#pragma once

// What the dataset's files share (not installed, not for other modules): the build folder's
// layout and the child-process runner.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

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

// Runs argv with its stderr streamed line by line to on_line (and stdout to the same place),
// stdin from /dev/null; the child dies with this process. Returns the exit status.
int run_streaming(const std::vector<std::string>& args,
                  const std::function<void(const std::string&)>& on_line);

}  // namespace autogdm
