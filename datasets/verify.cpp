#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/sha256.hpp"
#include "dataset.hpp"
#include "dataset_files.hpp"

namespace autogdm {
namespace fs = std::filesystem;

std::vector<std::string> verify_dataset(const fs::path& dir) {
  std::vector<std::string> problems;
  fs::path manifest_path = dir / kManifestFile;
  if (!fs::exists(manifest_path))
    return {manifest_path.string() + ": missing (not a dataset, or never collected)"};
  Json m;
  try {
    m = read_json_file(manifest_path);
  } catch (const Error& e) {
    return {e.what()};
  }
  if (m.value("format", "") != "autogdm.dataset")
    return {manifest_path.string() + ": not an autogdm dataset manifest"};
  if (m.value("format_version", 0) > 1)
    return {manifest_path.string() + ": dataset format version " +
            std::to_string(m.value("format_version", 0)) + " is newer than this autogdm reads (1)"};
  for (const Json& e : m["environments"]) {
    std::string name = e.value("name", "?"), status = e.value("status", "?");
    fs::path env_dir = dir / name;
    if (status == "pending") {
      problems.push_back(env_dir.string() + ": not built (pending); rerun autogdm dataset build");
      continue;
    }
    if (status != "done") continue;  // failed at build time, with its reason in the manifest
    for (const auto& [rel, sha] : e["files"].items()) {
      fs::path file = env_dir / rel;
      if (!fs::exists(file)) {
        problems.push_back(file.string() + ": missing");
      } else if (sha256_file_hex(file) != sha.get<std::string>()) {
        problems.push_back(file.string() +
                           ": SHA-256 differs from the manifest (damaged or changed)");
      }
    }
    for (const char* field : {"gas.h5", "wind.h5"}) {
      fs::path file = env_dir / field;
      if (!fs::exists(file)) continue;
      try {
        FieldFile f(file);
        for (size_t k = 0; k < f.frame_count(); ++k) f.read_frame(k);  // every chunk's checksum
      } catch (const Error& err) {
        problems.push_back(std::string(err.what()));
      }
    }
    try {
      Json env = read_json_file(env_dir / "env.json");
      if (env.value("format", "") != "autogdm-environment")
        problems.push_back((env_dir / "env.json").string() + ": not an autogdm environment record");
    } catch (const Error& err) {
      problems.push_back(err.what());
    }
  }
  return problems;
}

}  // namespace autogdm
