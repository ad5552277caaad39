#include "bench_runner.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>

#include "autogdm/formats/number_format.hpp"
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
  std::vector<fs::path> paths = find_environments(config.dataset);
  // Open every gas file first: a bad one stops the benchmark before any run, naming the file.
  for (const fs::path& p : paths) FieldFile check(fs::is_directory(p) ? p / "gas.h5" : p);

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
  results.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return results;
}

}  // namespace autogdm
