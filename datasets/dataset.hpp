#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/pipeline/yaml_json.hpp"

namespace autogdm {

// CFD processes per environment when the recipe does not say (solve: np): a dataset's bytes
// depend on it, so it is never derived from the machine or the job count.
inline constexpr int kDefaultSolverProcesses = 2;

// A dataset folder D (docs/dataset.md):
//   D/dataset.json           what was asked: count, seed, preset, the config, the command
//   D/configs/env-K.yaml     the config `autogdm run` gets for environment K (seeds, cores)
//   D/env-K/                 the environment folders (the stage contract)
//   D/.build/env-K.json      each environment's build status, written atomically by its job
//   D/manifest.json          every environment, status, timings, the SHA-256 of every file
//   D/README.md, D/contact_sheet.png   the dataset card
struct DatasetPlan {
  std::filesystem::path dir;
  int count = 0;
  uint64_t seed = 1;
  std::string preset;              // empty: the config's or envgen's default
  Json config = Json::object();    // the user's YAML config as JSON (sections per stage)
  std::string command;             // as typed, for the card
  int retries = 2;                 // fresh boundary choices after a CFD failure
  bool require_converged = false;  // an unsteady or capped solve counts as a CFD failure
  int solver_cores = 2;            // solve --np of each environment: part of the recipe
};

std::string environment_name(int index, int count);

// Seeds of environment k's stages: from (seed, k) only, so environment k is the same whatever
// the count, the jobs or the executor. The case seed changes with each retry.
struct EnvironmentSeeds {
  long long envgen = 0, case_seed = 0, disperse = 0;
};
EnvironmentSeeds environment_seeds(uint64_t seed, int index, int attempt);

// Writes D/dataset.json, or checks that an existing one asks for the same dataset (count may
// grow); returns the plan as recorded.
// Writes the plan (dataset.json) for a new folder; for one begun before, checks that seed, preset
// and config agree and keeps the CFD process count it was begun with. Returns the plan to build.
DatasetPlan prepare_dataset(const DatasetPlan& plan);
// A tar archive through zstd (`level`), each (file, name in the archive) streamed in: what
// publish writes; exposed for the tests. Files of 8 GiB and more get GNU base-256 sizes.
void write_tar_zstd(const std::filesystem::path& archive,
                    const std::vector<std::pair<std::filesystem::path, std::string>>& files,
                    int level);
DatasetPlan write_plan(const DatasetPlan& plan);
DatasetPlan read_plan(const std::filesystem::path& dir);

// Builds environment `index` with `autogdm run` (the executable next to this one), retrying CFD
// failures with a fresh boundary choice, and writes its status file. A finished environment is
// left alone. Returns the status. on_stage is called with each stage `autogdm run` starts.
Json build_environment(const DatasetPlan& plan, int index,
                       const std::function<void(const std::string&)>& on_stage = {});

// Merges the status files into manifest.json and writes the card (README.md, contact_sheet.png).
Json collect_dataset(const std::filesystem::path& dir);

// Checks a dataset: manifest present and readable, every listed file present with its SHA-256,
// env.json, gas.h5 and wind.h5 of a format this tool reads, every environment done or failed.
// Returns the problems, each naming its file; empty when the dataset is sound.
std::vector<std::string> verify_dataset(const std::filesystem::path& dir);

// Writes ARCHIVE_DIR/NAME.tar.zst (the dataset folder as NAME/, no build files), NAME.sha256 and
// the card beside it. Returns the archive's path.
std::filesystem::path publish_dataset(const std::filesystem::path& dir,
                                      const std::filesystem::path& archive_dir);

// The files of an environment folder that belong to the dataset (not the solver's working copy).
std::vector<std::filesystem::path> environment_files(const std::filesystem::path& env_dir);

}  // namespace autogdm
