#include "bench_runner.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/sha256.hpp"
#include "autogdm/pipeline/parallel.hpp"
#include "autogdm/pipeline/random.hpp"
#include "plugins/lib_controller.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

std::string safe_name(const std::string& s) {
  std::string out;
  for (char c : s)
    out +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  return out;
}

// The SHA-256 the dataset's manifest records for an environment's gas.h5 and wind.h5 (and the
// name of the manifest), so bench scores on what the dataset published and nothing else.
struct RecordedFields {
  std::string manifest;
  std::map<std::string, std::map<std::string, std::string>> sha;  // environment -> file -> hash
};

RecordedFields recorded_fields(const fs::path& dataset) {
  RecordedFields r;
  fs::path manifest = dataset / "manifest.json";
  if (!fs::is_directory(dataset) || !fs::exists(manifest)) return r;
  r.manifest = manifest.string();
  Json m = read_json_file(manifest);
  for (const Json& e : m.value("environments", Json::array())) {
    if (e.value("status", "") != "done" || !e.contains("files") || !e["files"].is_object())
      continue;
    auto& files = r.sha[e.value("name", "")];
    for (const char* f : {"gas.h5", "wind.h5"})
      if (e["files"].contains(f) && e["files"][f].is_string()) files[f] = e["files"][f];
  }
  return r;
}

// The fields of one environment bench reads, each with the SHA-256 it has now.
std::vector<std::pair<fs::path, std::string>> field_hashes(const fs::path& env, bool wind) {
  std::vector<std::pair<fs::path, std::string>> out;
  fs::path dir = fs::is_directory(env) ? env : env.parent_path();
  for (const char* f : {"gas.h5", "wind.h5"}) {
    if (std::string(f) == "wind.h5" && !wind) continue;
    fs::path file = fs::is_directory(env) ? dir / f : (std::string(f) == "gas.h5" ? env : dir / f);
    if (fs::exists(file)) out.push_back({file, sha256_file_hex(file)});
  }
  return out;
}

// Checks an environment's fields against the manifest; throws naming the file.
void check_against_manifest(const RecordedFields& recorded, const fs::path& env, bool wind,
                            const std::string& when) {
  if (recorded.manifest.empty()) return;
  std::string name = fs::absolute(env).lexically_normal().filename().string();
  auto it = recorded.sha.find(name);
  if (it == recorded.sha.end())
    throw Error(env.string() + ": not listed as done in " + recorded.manifest);
  for (const auto& [file, sha] : field_hashes(env, wind)) {
    std::string f = file.filename().string();
    auto want = it->second.find(f);
    if (want == it->second.end())
      throw Error(file.string() + ": " + recorded.manifest + " records no SHA-256 for it");
    if (want->second != sha)
      throw Error(file.string() + ": its SHA-256 differs from the one " + recorded.manifest +
                  " records (" + when + "); nothing was scored (autogdm dataset verify " +
                  fs::path(recorded.manifest).parent_path().string() + ")");
  }
}

}  // namespace

std::vector<fs::path> find_environments(const fs::path& dataset) {
  if (!fs::exists(dataset))
    throw Error(dataset.string() + ": no such dataset or environment folder");
  if (fs::is_regular_file(dataset) || fs::exists(dataset / "gas.h5")) return {dataset};
  std::vector<fs::path> found;
  // A dataset built by autogdm dataset: the environments its manifest lists as done.
  if (fs::exists(dataset / "manifest.json")) {
    Json manifest = read_json_file(dataset / "manifest.json");
    for (const Json& e : manifest.value("environments", Json::array()))
      if (e.value("status", "") == "done") found.push_back(dataset / e.value("name", ""));
    if (found.empty())
      throw Error((dataset / "manifest.json").string() + ": lists no finished environment");
    return found;
  }
  for (const auto& entry : fs::directory_iterator(dataset)) {
    if (entry.is_directory() && fs::exists(entry.path() / "gas.h5")) found.push_back(entry.path());
  }
  std::sort(found.begin(), found.end());
  if (found.empty()) {
    throw Error(
        dataset.string() +
        ": holds no gas.h5 and no environment folders with one (run autogdm run DIR first)");
  }
  return found;
}

RunResult run_controller(const ControllerSpec& spec, const World& world, const SimOptions& sim,
                         const std::vector<Spawn>& spawns, uint64_t controller_seed,
                         const RunContext& context) {
  auto run_once = [&]() {
    RunResult result;
    try {
      std::unique_ptr<Controller> controller = spec.make(context);
      result = simulate(world, sim, *controller, spawns, controller_seed);
      if (result.ok) ControllerSpec::finish(*controller);
    } catch (const ControllerFailure& failure) {
      result = RunResult{};
      result.ok = false;
      result.failure = failure.what();
    }
    return result;
  };
  // Plug-ins run in processes of their own (lib: in autogdm-plugin-host, exec: as given); the
  // simulation and its scores are computed here, out of their reach.
  RunResult out = run_once();
  if (!out.ok) {
    out.failure = spec.failure(out.failure);
    score_failed_run(out, world, sim, spawns);  // a miss, never left out (docs/benchmark.md)
  }
  out.environment = world.name;
  return out;
}

// Every run's result is held in memory until the report is written, and with --tracks all every
// track point too: the products of the options are checked against a stated budget before any
// run (issue 35 item 3), with the estimate in the message.
namespace {
constexpr double kMaxRuns = 1e7;         // results of about 0.5 kB each
constexpr double kMaxTrackPoints = 1e8;  // about 64 bytes each in memory and in tracks.csv

void check_bench_budget(const BenchConfig& config, size_t controllers, size_t environments) {
  const double runs = double(controllers) * double(environments) * double(config.repeats);
  const std::string product = std::to_string(controllers) + " controller(s) x " +
                              std::to_string(environments) + " environment(s) x --repeats " +
                              std::to_string(config.repeats);
  if (!(runs <= kMaxRuns))
    throw Error(product + " = " + format_significant(runs, 3) +
                " runs, more than the 1e7 one bench may hold; split the dataset or lower "
                "--repeats");
  if (config.tracks != "all") return;
  const double points =
      runs * double(config.sim.agents) * std::ceil(config.sim.run_length / config.track_dt);
  if (!(points <= kMaxTrackPoints))
    throw Error("--tracks all: " + product + " x --agents " + std::to_string(config.sim.agents) +
                " x (--run-length " + format_number(config.sim.run_length) + " s / --track-dt " +
                format_number(config.track_dt) + " s) = " + format_significant(points, 3) +
                " track points, more than the 1e8 (about 6 GB) one tracks.csv may hold; use "
                "--tracks plots, a longer --track-dt or fewer runs");
}
}  // namespace

uint64_t spawn_seed(uint64_t seed, const std::string& environment, int repeat) {
  return mix_seed(mix_seed(seed, fnv1a(environment)), uint64_t(repeat));
}

BenchResults run_benchmark(
    const BenchConfig& config,
    const std::function<void(const World&, size_t, const BenchResults&)>& after_environment) {
  auto started = std::chrono::steady_clock::now();
  BenchResults results;
  results.repeats = config.repeats;
  results.success_radius = config.sim.success_radius;
  for (const std::string& text : config.controllers) {
    results.controllers.push_back(parse_controller_spec(text, &config.limits));
    for (size_t k = 0; k + 1 < results.controllers.size(); ++k) {
      if (results.controllers[k].label == results.controllers.back().label) {
        throw Error("--controller " + text + ": its label '" + results.controllers.back().label +
                    "' is taken by an earlier one; name it with LABEL=" + text);
      }
    }
  }
  // Which controllers' scores rest on trust rather than on the confinement (docs/plugins.md).
  bool confined_any = false;
  for (const ControllerSpec& spec : results.controllers) {
    std::string kind = spec.kind(), why;
    if (kind == "lib" && config.limits.lib_in_process)
      why = "lib: loaded into bench (--lib-isolation none)";
    else if (kind == "python" && spec.describe().value("isolation", "") != "host")
      why = "py: run inside bench (--py-isolation none)";
    else if (kind == "lib" || kind == "exec" || kind == "python")
      confined_any = true;
    results.trusted.push_back(why);
  }
  if (confined_any) {
    std::string gaps = confinement_gaps();
    if (!gaps.empty()) {
      std::cerr << "bench: the plug-in confinement is incomplete on this machine (" << gaps
                << "): plug-ins' scores are marked trusted\n";
      for (size_t c = 0; c < results.controllers.size(); ++c) {
        std::string kind = results.controllers[c].kind();
        if (results.trusted[c].empty() && kind != "builtin")
          results.trusted[c] = "confinement incomplete: " + gaps;
      }
    }
  }
  std::vector<fs::path> paths = find_environments(config.dataset);
  check_bench_budget(config, results.controllers.size(), paths.size());
  // Open every gas file first: a bad one stops the benchmark before any run, naming the file.
  for (const fs::path& p : paths) FieldFile check(fs::is_directory(p) ? p / "gas.h5" : p);
  // What is scored is what the dataset's manifest vouches for, before the runs and after them.
  const RecordedFields recorded = recorded_fields(config.dataset);
  const bool wind = config.world.anemometer;
  for (const fs::path& p : paths) check_against_manifest(recorded, p, wind, "before the runs");
  results.dataset_verified = !recorded.manifest.empty();

  const size_t nc = results.controllers.size(), ne = paths.size(), nr = size_t(config.repeats);
  results.runs.assign(nc, std::vector<RunResult>(ne * nr));
  int threads = config.threads > 0 ? config.threads : default_threads();
  ThreadPool pool(threads);
  const size_t total = nc * ne * nr;
  std::atomic<size_t> done{0};
  std::mutex progress_mutex;
  auto last_print = std::chrono::steady_clock::now() - std::chrono::seconds(10);

  for (size_t e = 0; e < ne; ++e) {
    EnvironmentInfo info;
    info.path = paths[e];
    info.name = fs::absolute(paths[e]).lexically_normal().filename().string();
    World world;
    std::vector<std::vector<Spawn>> spawns(nr);
    try {
      world = load_world(paths[e], config.world);
      info.name = world.name;
      info.gas_sha256 = world.gas_sha256;
      info.source = world.source;
      info.flight_height = world.flight_height;
      for (size_t r = 0; r < nr; ++r)
        spawns[r] = spawns_for(world, config.sim, spawn_seed(config.seed, world.name, int(r)));
    } catch (const Error& error) {
      info.failure = error.what();
      std::cerr << "bench: environment " << info.name << " fails all its runs: " << info.failure
                << '\n';
    }
    results.environments.push_back(info);

    std::atomic<size_t> next{0};
    pool.run([&](int) {
      for (;;) {
        size_t job = next++;
        if (job >= nc * nr) return;
        size_t c = job / nr, r = job % nr;
        const ControllerSpec& spec = results.controllers[c];
        RunResult& out = results.runs[c][e * nr + r];
        if (!info.failure.empty()) {
          out.environment = info.name;
          out.ok = false;
          out.counted = false;  // the environment's fault, the same for every controller
          out.failure = info.failure;
        } else {
          RunContext context = config.limits;
          context.log = config.out / "logs" / safe_name(spec.label) /
                        (safe_name(info.name) + "-r" + std::to_string(r) + ".log");
          uint64_t controller_seed = mix_seed(spawn_seed(config.seed, info.name, int(r)), 1);
          SimOptions sim = config.sim;
          if (config.tracks == "all" || (r == 0 && int(e) < config.plot_runs))
            sim.track_every = config.track_dt;
          out = run_controller(spec, world, sim, spawns[r], controller_seed, context);
          if (out.ok) spec.after_run(context.log);
        }
        out.repeat = int(r);
        size_t finished = ++done;
        if (config.quiet) continue;
        std::lock_guard lock(progress_mutex);
        auto now = std::chrono::steady_clock::now();
        if (now - last_print < std::chrono::seconds(2) && finished != total) continue;
        last_print = now;
        double elapsed = std::chrono::duration<double>(now - started).count();
        double eta = elapsed / double(finished) * double(total - finished);
        std::cerr << "bench: environment " << e + 1 << "/" << ne << " (" << info.name << "), runs "
                  << finished << "/" << total << ", ETA " << format_duration(eta) << '\n';
      }
    });
    if (after_environment && info.failure.empty()) after_environment(world, e, results);
  }
  for (const fs::path& p : paths)
    check_against_manifest(recorded, p, wind, "it changed during the run");
  results.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return results;
}

}  // namespace autogdm
