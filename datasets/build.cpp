#include <algorithm>
#include <chrono>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "autogdm/benchmark/plume.hpp"
#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/png_file.hpp"
#include "autogdm/formats/sha256.hpp"
#include "autogdm/pipeline/child_process.hpp"
#include "dataset.hpp"
#include "dataset_files.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

fs::path self_dir() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : self.parent_path();
}

std::string autogdm_executable() {
  fs::path sibling = self_dir() / "autogdm";
  return fs::exists(sibling) ? sibling.string() : std::string("autogdm");
}

// Time-averaged gas at the source height: the fraction of free cells above 1 ppm, and a thumbnail.
Json plume_statistics(const fs::path& env_dir, const fs::path& thumbnail) {
  MeanPlume p = mean_plume(env_dir);
  size_t free = 0, above = 0;
  for (size_t n = 0; n < p.mean.size(); ++n) {
    if (p.solid[n]) continue;
    ++free;
    above += p.mean[n] > 1.0f;
  }
  cv::Mat small, img = plume_picture(p.nx, p.ny, p.solid, p.mean, 70);
  double scale = 160.0 / std::max(p.nx, p.ny);
  cv::resize(img, small, cv::Size(), scale, scale, cv::INTER_AREA);
  write_png(thumbnail, small);
  return {{"plume_area_fraction", free ? double(above) / double(free) : 0.0},
          {"peak_mean_ppm", p.top},
          {"source", {p.source[0], p.source[1], p.source[2]}}};
}

}  // namespace

// The solve's verdict: converged, unsteady, capped, or transient (pimpleFoam); "unknown" for
// an environment solved before verdicts were recorded.
std::string solve_state(const fs::path& env_dir) {
  fs::path env = env_dir / "env.json";
  if (!fs::exists(env)) return "unknown";
  Json solve = read_json_file(env)["stages"].value("solve", Json::object());
  const Json& result = solve.value("result", Json::object());
  if (result.contains("outcome") && result["outcome"].is_string())
    return result["outcome"].get<std::string>();
  return "unknown";
}

Json build_environment(const DatasetPlan& plan, int index,
                       const std::function<void(const std::string&)>& on_stage) {
  std::string name = environment_name(index, plan.count);
  fs::path env_dir = plan.dir / name, status_file = status_path(plan.dir, name);
  if (fs::exists(status_file)) {
    Json done = read_json_file(status_file);
    if (done.value("status", "") == "done" && fs::exists(env_dir / "gas.h5")) return done;
  }
  auto started = std::chrono::steady_clock::now();
  Json status = {{"name", name}, {"index", index}, {"status", "failed"}};
  std::string reason;
  Json stage_seconds = Json::object();
  int attempt = 0;
  for (; attempt <= plan.retries; ++attempt) {
    EnvironmentSeeds seeds = environment_seeds(plan.seed, index, attempt);
    Json config = plan.config.is_object() ? plan.config : Json::object();
    config["envgen"]["seed"] = std::to_string(seeds.envgen);
    if (!plan.preset.empty()) config["envgen"]["preset"] = plan.preset;
    config["case"]["seed"] = std::to_string(seeds.case_seed);
    config["disperse"]["seed"] = std::to_string(seeds.disperse);
    config["solve"]["np"] = std::to_string(plan.solver_cores);
    fs::path config_path = plan.dir / "configs" / (name + ".yaml");
    write_file_atomic(config_path, std::string("# autogdm dataset: the config of ") + name + "\n" +
                                       json_to_yaml(config) + "\n");
    status["seeds"] = {
        {"envgen", seeds.envgen}, {"case", seeds.case_seed}, {"disperse", seeds.disperse}};
    fs::create_directories(env_dir / "logs");
    std::ofstream log(env_dir / "logs" / "run.log", std::ios::app);
    log << "# autogdm dataset: attempt " << attempt + 1 << "\n";
    std::string last_error, current;
    auto stage_started = std::chrono::steady_clock::now();
    // Stage wall times from when `autogdm run` announces each stage (a skipped one costs 0).
    auto close_stage = [&] {
      if (current.empty()) return;
      stage_seconds[current] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_started).count();
      current.clear();
    };
    int rc =
        run_child({autogdm_executable(), "run", env_dir.string(), "--config", config_path.string()},
                  [&](const std::string& line) {
                    log << line << '\n';
                    log.flush();
                    size_t at = line.find("] ");
                    if (line.rfind("autogdm run: [", 0) == 0 && at != std::string::npos) {
                      close_stage();
                      if (line.find(": running") != std::string::npos) {
                        current = line.substr(at + 2, line.find(':', at) - at - 2);
                        stage_started = std::chrono::steady_clock::now();
                        if (on_stage) on_stage(current);
                      }
                    }
                    if (line.find("error") != std::string::npos) last_error = line;
                  });
    close_stage();
    if (rc == 0 && fs::exists(env_dir / "gas.h5")) {
      std::string state = solve_state(env_dir);
      if (!plan.require_converged || state == "converged") {
        reason.clear();
        break;
      }
      // --require-converged: another boundary pair, as after a CFD failure.
      reason = "stage solve not converged (" + state + "; --require-converged), see " +
               (env_dir / "status.json").string();
      log << "# autogdm dataset: " << reason << "\n";
      continue;
    }
    reason =
        last_error.empty() ? "autogdm run exited with status " + std::to_string(rc) : last_error;
    // Only a CFD failure (mesh failed, diverged, timed out) is worth a fresh boundary choice.
    bool cfd = reason.find("stage solve failed") != std::string::npos ||
               reason.find("stage case failed") != std::string::npos;
    if (!cfd) break;
  }
  status["attempts"] = std::min(attempt + 1, plan.retries + 1);
  status["build_seconds"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (reason.empty()) {
    status["status"] = "done";
    Json env = read_json_file(env_dir / "env.json");
    status["stage_seconds"] = stage_seconds;
    const Json& r = env["stages"];
    status["statistics"] = plume_statistics(env_dir, thumbnail_path(plan.dir, name));
    status["statistics"]["free_fraction"] = r["envgen"]["result"].value("free_fraction", 0.0);
    // The speed of the pair the solve ended with (a retry's, after a divergence), not the
    // case stage's first pair.
    status["statistics"]["inlet_speed"] =
        r["solve"]["result"].value("inlet_speed", r["case"]["result"].value("inlet_speed", 0.0));
    status["statistics"]["cfd_cells"] = r["solve"]["result"].value("cfd_cells", 0);
    status["solve_state"] = solve_state(env_dir);
    Json files = Json::object();
    for (const fs::path& f : environment_files(env_dir))
      files[f.generic_string()] = sha256_file_hex(env_dir / f);
    status["files"] = files;
  } else {
    status["failure"] = reason;
  }
  write_json_file(status_file, status);
  return status;
}

}  // namespace autogdm
