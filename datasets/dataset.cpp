#include "dataset.hpp"

#include <algorithm>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/random.hpp"
#include "dataset_files.hpp"

namespace autogdm {
namespace fs = std::filesystem;

std::string environment_name(int index, int count) {
  int width = 4;
  for (int n = count - 1; n >= 10000; n /= 10) ++width;
  std::string digits = std::to_string(index);
  return "env-" + std::string(size_t(std::max(0, width - int(digits.size()))), '0') + digits;
}

EnvironmentSeeds environment_seeds(uint64_t seed, int index, int attempt) {
  auto draw = [&](uint64_t stream) { return (long long)(mix_seed(seed, stream) & 0x7fffffffULL); };
  EnvironmentSeeds s;
  s.envgen = draw(uint64_t(index) * 4);
  s.case_seed = draw(uint64_t(index) * 4 + 1) + attempt * 1000003LL;
  s.disperse = draw(uint64_t(index) * 4 + 2);
  return s;
}

DatasetPlan read_plan(const fs::path& dir) {
  fs::path path = dir / kPlanFile;
  if (!fs::exists(path))
    throw Error(path.string() + ": missing; is " + dir.string() +
                " a dataset (autogdm dataset build)?");
  Json j = read_json_file(path);
  DatasetPlan p;
  try {
    if (j.at("format") != "autogdm.dataset-plan")
      throw Error(path.string() + ": not an autogdm dataset plan");
    p.dir = dir;
    p.count = j.at("count");
    p.seed = j.at("seed");
    p.preset = j.at("preset");
    p.config = j.at("config");
    p.command = j.at("command");
    p.retries = j.at("retries");
    p.solver_cores = j.value("solver_cores", 1);
    p.require_converged = j.value("require_converged", false);
  } catch (const Json::exception& e) {
    throw Error(path.string() + ": damaged plan: " + e.what());
  }
  return p;
}

DatasetPlan prepare_dataset(const DatasetPlan& plan) {
  fs::create_directories(plan.dir / ".build");
  fs::create_directories(plan.dir / "configs");
  fs::path path = plan.dir / kPlanFile;
  if (fs::exists(path)) {
    DatasetPlan old = read_plan(plan.dir);
    if (old.seed != plan.seed || old.preset != plan.preset || old.config != plan.config) {
      throw Error(path.string() +
                  ": this folder holds a dataset built with another seed, preset or config; "
                  "use another --out, or the same options to resume it");
    }
    // Resumed with the process count it was begun with (folders begun before the count was part
    // of the recipe recorded cores / jobs), so its environments stay alike.
    DatasetPlan resumed = plan;
    resumed.solver_cores = old.solver_cores;
    return write_plan(resumed);
  }
  return write_plan(plan);
}

DatasetPlan write_plan(const DatasetPlan& plan) {
  fs::path path = plan.dir / kPlanFile;
  Json j = {{"format", "autogdm.dataset-plan"},
            {"version", 1},
            {"count", plan.count},
            {"seed", plan.seed},
            {"preset", plan.preset},
            {"config", plan.config},
            {"command", plan.command},
            {"retries", plan.retries},
            {"solver_cores", plan.solver_cores},
            {"require_converged", plan.require_converged}};
  write_json_file(path, j);
  return plan;
}

std::vector<fs::path> environment_files(const fs::path& env_dir) {
  std::vector<fs::path> files;
  if (!fs::exists(env_dir)) return files;
  for (auto it = fs::recursive_directory_iterator(env_dir);
       it != fs::recursive_directory_iterator(); ++it) {
    fs::path rel = fs::relative(it->path(), env_dir);
    if (it->is_directory() &&
        (rel == "cfd" || rel == "cfd.new" || rel == "cfd.old" || rel == "pics" || rel == "bench")) {
      it.disable_recursion_pending();  // the solver's working copy, pictures, reports
      continue;
    }
    if (it->is_regular_file() && rel.filename().string().find(".tmp") == std::string::npos)
      files.push_back(rel);
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace autogdm
