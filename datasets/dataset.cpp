#include "dataset.hpp"

#include <H5public.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/png_file.hpp"
#include "autogdm/formats/sha256.hpp"
#include "autogdm/pipeline/random.hpp"
#include "autogdm/pipeline/version.hpp"
#include "world.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

constexpr const char* kPlanFile = "dataset.json";
constexpr const char* kManifestFile = "manifest.json";

fs::path status_path(const fs::path& dir, const std::string& name) {
  return dir / ".build" / (name + ".json");
}
fs::path thumbnail_path(const fs::path& dir, const std::string& name) {
  return dir / ".build" / (name + ".png");
}

fs::path self_dir() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : self.parent_path();
}

std::string autogdm_executable() {
  fs::path sibling = self_dir() / "autogdm";
  return fs::exists(sibling) ? sibling.string() : std::string("autogdm");
}

// Runs argv with its stderr streamed line by line to on_line (and stdout to the same place),
// stdin from /dev/null; the child dies with this process. Returns the exit status.
int run_streaming(const std::vector<std::string>& args,
                  const std::function<void(const std::string&)>& on_line) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    throw Error(std::string("cannot create a pipe: ") + std::strerror(errno));
  pid_t parent = getpid();
  pid_t pid = fork();
  if (pid < 0) throw Error(std::string("cannot fork: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    int null = open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, STDIN_FILENO);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    std::string message = std::string("cannot run ") + argv[0] + ": " + std::strerror(errno) + "\n";
    (void)!write(STDERR_FILENO, message.data(), message.size());
    _exit(127);
  }
  close(fds[1]);
  std::string buffer;
  char chunk[4096];
  for (;;) {
    ssize_t n = read(fds[0], chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    buffer.append(chunk, size_t(n));
    for (size_t nl; (nl = buffer.find('\n')) != std::string::npos;) {
      on_line(buffer.substr(0, nl));
      buffer.erase(0, nl + 1);
    }
  }
  if (!buffer.empty()) on_line(buffer);
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string version_of_package(const std::string& package) {
  std::string version;
  run_streaming({"dpkg-query", "-W", "-f=${Version}", package}, [&](const std::string& line) {
    if (version.empty()) version = line;
  });
  return version.find("no packages") != std::string::npos ? "" : version;
}

// Time-averaged gas at the source height: the fraction of free cells above 1 ppm, and a thumbnail.
Json plume_statistics(const fs::path& env_dir, const fs::path& thumbnail) {
  World w = load_world(env_dir, {-1, false});
  std::vector<float> mean = w.gas.time_average();
  size_t free = 0, above = 0;
  double top = 0;
  for (size_t n = 0; n < mean.size(); ++n) {
    if (w.solid[n]) continue;
    ++free;
    above += mean[n] > 1.0f;
    top = std::max(top, double(mean[n]));
  }
  cv::Mat img(w.ny, w.nx, CV_8UC3);
  for (int j = 0; j < w.ny; ++j) {
    for (int i = 0; i < w.nx; ++i) {
      size_t n = size_t(j) * w.nx + i;
      double u =
          top > 0 ? std::clamp(std::log1p(std::max(0.0f, mean[n])) / std::log1p(top), 0.0, 1.0) : 0;
      cv::Vec3b c(uint8_t(255 * (1 - u)), uint8_t(255 * (1 - 0.75 * u)), 255);
      if (w.solid[n]) c = cv::Vec3b(70, 70, 70);
      img.at<cv::Vec3b>(w.ny - 1 - j, i) = c;
    }
  }
  cv::Mat small;
  double scale = 160.0 / std::max(w.nx, w.ny);
  cv::resize(img, small, cv::Size(), scale, scale, cv::INTER_AREA);
  write_png(thumbnail, small);
  return {{"plume_area_fraction", free ? double(above) / double(free) : 0.0},
          {"peak_mean_ppm", top},
          {"source", {w.source.x, w.source.y, w.source_z}}};
}

}  // namespace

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
  }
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
    int rc = run_streaming(
        {autogdm_executable(), "run", env_dir.string(), "--config", config_path.string()},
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
    status["statistics"]["inlet_speed"] = r["case"]["result"].value("inlet_speed", 0.0);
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

std::string solve_summary(const std::map<std::string, int>& states) {
  if (states.empty()) return "none";
  std::string out;
  for (const auto& [state, n] : states)
    out += (out.empty() ? "" : ", ") + std::to_string(n) + " " + state;
  return out;
}

Json collect_dataset(const fs::path& dir) {
  DatasetPlan plan = read_plan(dir);
  Json envs = Json::array();
  int done = 0, failed = 0;
  std::map<std::string, int> solve_states;
  std::vector<double> free_fraction, inlet, plume;
  std::map<std::string, std::vector<double>> stage_time;
  for (int k = 0; k < plan.count; ++k) {
    std::string name = environment_name(k, plan.count);
    fs::path s = status_path(dir, name);
    Json e = fs::exists(s) ? read_json_file(s)
                           : Json{{"name", name}, {"index", k}, {"status", "pending"}};
    if (e["status"] == "done") {
      ++done;
      ++solve_states[e.value("solve_state", std::string("unknown"))];
      free_fraction.push_back(e["statistics"]["free_fraction"]);
      inlet.push_back(e["statistics"]["inlet_speed"]);
      plume.push_back(e["statistics"]["plume_area_fraction"]);
      for (const auto& [stage, t] : e["stage_seconds"].items()) stage_time[stage].push_back(t);
    }
    if (e["status"] == "failed") ++failed;
    envs.push_back(e);
  }
  unsigned major, minor, release;
  H5get_libversion(&major, &minor, &release);
  Json manifest = {{"format", "autogdm.dataset"},
                   {"format_version", 1},
                   {"tool", {{"name", "autogdm"}, {"version", kAutogdmVersion}}},
                   {"versions",
                    {{"autogdm", kAutogdmVersion},
                     {"openfoam", version_of_package("openfoam")},
                     {"hdf5", std::to_string(major) + "." + std::to_string(minor) + "." +
                                  std::to_string(release)},
                     {"zstd", ZSTD_versionString()},
                     {"gas_format", std::to_string(kFieldFormatMajor) + "." +
                                        std::to_string(kFieldFormatMinor)}}},
                   {"count", plan.count},
                   {"seed", plan.seed},
                   {"preset", plan.preset},
                   {"config", plan.config},
                   {"command", plan.command},
                   {"done", done},
                   {"failed", failed},
                   {"solve_states", solve_states},
                   {"environments", envs}};
  write_json_file(dir / kManifestFile, manifest);

  // The card.
  auto stats = [](std::vector<double> v, int digits) {
    if (v.empty()) return std::string("-");
    std::sort(v.begin(), v.end());
    double mean = 0;
    for (double x : v) mean += x / double(v.size());
    return format_significant(v.front(), digits) + " / " +
           format_significant(v[v.size() / 2], digits) + " / " + format_significant(mean, digits) +
           " / " + format_significant(v.back(), digits);
  };
  std::ostringstream card;
  card << "# " << fs::absolute(dir).lexically_normal().filename().string() << "\n\n"
       << "A set of " << plan.count << " indoor gas-dispersion environments generated by autogdm "
       << kAutogdmVersion
       << " (AutoGDM's pipeline: a generated floor plan, a steady OpenFOAM flow, GADEN's "
          "filament dispersion, compressed gas tensors), for scoring gas-source-localization "
          "controllers "
          "(`autogdm bench --dataset .`).\n\n"
       << "## How it was made\n\n```sh\n"
       << plan.command << "\n```\n\n"
       << "Seed " << plan.seed << (plan.preset.empty() ? "" : ", preset " + plan.preset)
       << "; each environment's exact config is in `configs/`, its stages' options and results in "
          "its "
          "`env.json`. Tools: OpenFOAM "
       << manifest["versions"]["openfoam"].get<std::string>() << ", HDF5 "
       << manifest["versions"]["hdf5"].get<std::string>() << ", zstd " << ZSTD_versionString()
       << ".\n\n"
       << "## Contents\n\n"
       << done << " environments complete, " << failed << " failed (reasons in "
       << "`manifest.json`), " << plan.count - done - failed
       << " pending. Flow verdicts of the complete ones: " << solve_summary(solve_states)
       << " (docs/solve.md: converged = the exported wind changed by less than the tolerance "
          "and the residuals are below theirs; unsteady = a flow that does not settle, averaged; "
          "capped = stopped at the iteration limit unconverged). Each folder holds "
          "`occupancy.png`, "
          "`flow_volume.stl`, `walls.stl`, the OpenFOAM `case/`, `boundaries.json`, `wind.h5` and "
          "`gas.h5` "
          "(docs/format.md of autogdm; h5py reads them after `import hdf5plugin`, ParaView through "
          "the "
          "`.xdmf` files).\n\n"
       << "| statistic (min / median / mean / max) | value |\n|---|---|\n"
       << "| free area fraction | " << stats(free_fraction, 3) << " |\n"
       << "| inlet speed [m/s] | " << stats(inlet, 3) << " |\n"
       << "| plume extent: free area at source height with a mean above 1 ppm | " << stats(plume, 3)
       << " |\n";
  for (const auto& [stage, t] : stage_time)
    card << "| " << stage << " wall time [s] | " << stats(t, 3) << " |\n";
  card << "\n![contact sheet](contact_sheet.png)\n\nEvery environment with its time-averaged plume "
          "at the "
          "source height (log scale).\n\n## Checking it\n\n```sh\nautogdm dataset verify .\n```\n\n"
          "## License\n\nTO FILL (e.g. CC-BY-4.0).\n\n## Citation\n\nTO FILL. Please also cite "
          "AutoGDM / "
          "Sniffy Bug: Duisterhof et al., IROS 2021.\n";
  write_file_atomic(dir / "README.md", card.str());

  // Contact sheet: the thumbnails in a grid, names below.
  int columns = std::max(1, std::min(10, int(std::ceil(std::sqrt(double(std::max(1, done)))))));
  int cell = 170, label = 18;
  int rows = std::max(1, (done + columns - 1) / columns);
  cv::Mat sheet(rows * (cell + label), columns * cell, CV_8UC3, cv::Scalar(255, 255, 255));
  int placed = 0;
  for (const Json& e : envs) {
    if (e["status"] != "done") continue;
    cv::Mat thumb = cv::imread(thumbnail_path(dir, e["name"]).string());
    int r = placed / columns, c = placed % columns;
    ++placed;
    if (thumb.empty()) continue;
    thumb.copyTo(sheet(cv::Rect(c * cell + 5, r * (cell + label) + 5,
                                std::min(thumb.cols, cell - 10), std::min(thumb.rows, cell - 10))));
    cv::putText(sheet, e["name"].get<std::string>(), {c * cell + 5, r * (cell + label) + cell + 8},
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  write_png(dir / "contact_sheet.png", sheet);
  return manifest;
}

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

namespace {

// A POSIX ustar archive written through a zstd stream.
class TarZstdWriter {
 public:
  TarZstdWriter(const fs::path& path, int level) : out_(path, std::ios::binary) {
    if (!out_) throw Error(path.string() + ": cannot write");
    cctx_ = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(cctx_, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(cctx_, ZSTD_c_checksumFlag, 1);
  }
  ~TarZstdWriter() { ZSTD_freeCCtx(cctx_); }

  void add_file(const fs::path& source, const std::string& name) {
    std::string data = read_file_bytes(source);
    char header[512] = {};
    std::string prefix, base = name;
    if (base.size() > 100) {
      size_t cut = name.rfind('/', 155);
      if (cut == std::string::npos || name.size() - cut - 1 > 100)
        throw Error(name + ": path too long for a ustar archive");
      prefix = name.substr(0, cut);
      base = name.substr(cut + 1);
    }
    std::memcpy(header, base.data(), base.size());
    // Zero-padded octal in width - 1 digits and a NUL, as ustar wants.
    auto octal = [&](size_t at, size_t width, uint64_t value) {
      for (size_t d = width - 1; d-- > 0; value >>= 3) header[at + d] = char('0' + (value & 7));
      header[at + width - 1] = '\0';
    };
    octal(100, 8, 0644);
    octal(108, 8, 0);
    octal(116, 8, 0);
    octal(124, 12, data.size());
    auto mtime = std::chrono::duration_cast<std::chrono::seconds>(
                     fs::last_write_time(source).time_since_epoch() -
                     (fs::file_time_type::clock::now().time_since_epoch() -
                      std::chrono::system_clock::now().time_since_epoch()))
                     .count();
    octal(136, 12, uint64_t(std::max<long long>(0, mtime)));
    header[156] = '0';
    std::memcpy(header + 257, "ustar", 6);
    std::memcpy(header + 263, "00", 2);
    std::memcpy(header + 345, prefix.data(), prefix.size());
    std::memset(header + 148, ' ', 8);
    unsigned sum = 0;
    for (unsigned char c : header) sum += c;
    octal(148, 7, sum);  // six digits, a NUL, then the space already there

    write(header, 512);
    write(data.data(), data.size());
    static const char zeros[512] = {};
    if (data.size() % 512) write(zeros, 512 - data.size() % 512);
  }

  void finish() {
    static const char zeros[1024] = {};
    write(zeros, 1024);
    flush(ZSTD_e_end);
    out_.close();
    if (!out_) throw Error("cannot finish the archive");
  }

 private:
  void write(const char* data, size_t size) {
    ZSTD_inBuffer in{data, size, 0};
    while (in.pos < in.size) step(in, ZSTD_e_continue);
  }
  void flush(ZSTD_EndDirective mode) {
    ZSTD_inBuffer in{nullptr, 0, 0};
    while (step(in, mode) != 0) {
    }
  }
  size_t step(ZSTD_inBuffer& in, ZSTD_EndDirective mode) {
    std::vector<char> buffer(ZSTD_CStreamOutSize());
    ZSTD_outBuffer out{buffer.data(), buffer.size(), 0};
    size_t left = ZSTD_compressStream2(cctx_, &out, &in, mode);
    if (ZSTD_isError(left)) throw Error(std::string("zstd: ") + ZSTD_getErrorName(left));
    out_.write(buffer.data(), std::streamsize(out.pos));
    return left;
  }
  std::ofstream out_;
  ZSTD_CCtx* cctx_;
};

}  // namespace

fs::path publish_dataset(const fs::path& dir, const fs::path& archive_dir) {
  std::vector<std::string> problems = verify_dataset(dir);
  if (!problems.empty()) {
    throw Error(dir.string() + ": does not verify (" + std::to_string(problems.size()) +
                " problems, first: " + problems.front() + "); run autogdm dataset verify");
  }
  Json m = read_json_file(dir / kManifestFile);
  std::string name = fs::absolute(dir).lexically_normal().filename().string();
  fs::create_directories(archive_dir);
  fs::path archive = archive_dir / (name + ".tar.zst");
  fs::path partial = archive_dir / (name + ".tar.zst.part");
  {
    TarZstdWriter tar(partial, 10);
    for (const char* top : {"dataset.json", "manifest.json", "README.md", "contact_sheet.png"})
      if (fs::exists(dir / top)) tar.add_file(dir / top, name + "/" + top);
    for (const Json& e : m["environments"]) {
      std::string env = e["name"];
      if (fs::exists(dir / "configs" / (env + ".yaml")))
        tar.add_file(dir / "configs" / (env + ".yaml"), name + "/configs/" + env + ".yaml");
      if (e["status"] != "done") continue;
      for (const auto& [rel, sha] : e["files"].items())
        tar.add_file(dir / env / rel, name + "/" + env + "/" + rel);
    }
    tar.finish();
  }
  fs::rename(partial, archive);
  write_file_atomic(archive_dir / (name + ".tar.zst.sha256"),
                    sha256_file_hex(archive) + "  " + archive.filename().string() + "\n");
  fs::copy_file(dir / "README.md", archive_dir / (name + ".README.md"),
                fs::copy_options::overwrite_existing);
  return archive;
}

}  // namespace autogdm
