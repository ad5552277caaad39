// bench-sim: simulated seconds per wall second of the swarm simulator (3 agents, sniffy-bug, one
// thread), and the per-step cost of the exec: protocol against the same runs with a built-in.
// With --lib (default the spiral example): the lib: host's cost per step through shared memory
// and through the pipes against the same library called in process.
// Usage: bench-sim [--dataset ENV_OR_DATASET] [--runs N] [--exec "COMMAND"] [--py FILE.py]
// With --py (default examples/python/ecoli_controller.py when it exists): the py: controller's
// cost per step against the ecoli built-in, whether its runs equal the built-in's, and the cost of
// the py: interface alone (a controller that returns the same zero array every step).
#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "autogdm/formats/number_format.hpp"
#include "bench_runner.hpp"
#include "controller_spec.hpp"
#include "sim/sim_options.hpp"
#include "sim/synthetic_environment.hpp"

using namespace autogdm;
namespace fs = std::filesystem;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// Wall seconds of each run of `spec` over the environments, repeats 0 .. runs-1; the results
// (without their wall times) into `results` when given.
// A controller that does nothing: the simulation's own cost.
class Idle : public Controller {
 public:
  void begin(const RunInfo&) override {}
  void step(std::span<const Observation>, std::span<Command>) override {}
};

std::vector<double> time_runs(const std::vector<World>& worlds, const SimOptions& sim,
                              const ControllerSpec* spec, int runs, const fs::path& logs,
                              std::vector<std::string>* results = nullptr,
                              const RunContext* given = nullptr) {
  std::vector<double> seconds;
  for (int r = 0; r < runs; ++r) {
    const World& w = worlds[size_t(r) % worlds.size()];
    std::vector<Spawn> spawns = draw_spawns(w, sim, spawn_seed(1, w.name, r));
    RunContext context = given ? *given : RunContext{};
    context.log = logs / ("run" + std::to_string(r) + ".log");
    auto t0 = std::chrono::steady_clock::now();
    std::unique_ptr<Controller> c = spec ? spec->make(context) : std::make_unique<Idle>();
    RunResult result = simulate(w, sim, *c, spawns, uint64_t(r));
    ControllerSpec::finish(*c);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (!result.ok) throw Error((spec ? spec->label : "idle") + ": run failed: " + result.failure);
    if (results) {
      result.wall_seconds = 0;
      results->push_back(run_result_to_json(result).dump());
    }
  }
  return seconds;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    fs::path dataset;
    int runs = 40;
    std::string exec = "python3 examples/controllers/upwind_ecoli.py";
    std::error_code ec;
    fs::path example_lib = fs::read_symlink("/proc/self/exe", ec).parent_path().parent_path() /
                           "examples" / "libspiral_controller.so";
    std::string lib = fs::exists(example_lib) ? example_lib.string() : "";
    std::string py = fs::exists("examples/python/ecoli_controller.py")
                         ? "examples/python/ecoli_controller.py"
                         : "";
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "--dataset" && i + 1 < argc)
        dataset = argv[++i];
      else if (a == "--runs" && i + 1 < argc)
        runs = std::max(1, std::atoi(argv[++i]));
      else if (a == "--exec" && i + 1 < argc)
        exec = argv[++i];
      else if (a == "--py" && i + 1 < argc)
        py = argv[++i];
      else if (a == "--lib" && i + 1 < argc)
        lib = argv[++i];
      else {
        std::cerr << "usage: bench-sim [--dataset PATH] [--runs N] [--exec \"COMMAND\"] "
                     "[--py FILE.py] [--lib PLUGIN.so]\n";
        return 2;
      }
    }
    fs::path temp = fs::temp_directory_path() / ("bench-sim-" + std::to_string(getpid()));
    if (dataset.empty()) {
      dataset = temp / "synthetic";
      write_synthetic_environment(dataset, {});
      std::cout << "environment: synthetic 10 x 10 m room with a wall and a door (no --dataset)\n";
    }
    std::vector<World> worlds;
    for (const fs::path& p : find_environments(dataset)) worlds.push_back(load_world(p, {}));
    // The protocol `autogdm bench` runs by default (the swarmulator rules).
    OptionSet defaults("bench");
    declare_sim_options(defaults);
    apply_rules(defaults);
    SimOptions sim = sim_options(defaults);
    std::cout << "environments: " << worlds.size() << ", 3 agents, 100 s runs, dt 0.1 s, rules "
              << sim.rules << ", one thread\n";

    ControllerSpec sniffy = parse_controller_spec("sniffy-bug:evolved");
    time_runs(worlds, sim, &sniffy, 3, temp);  // warm-up
    std::vector<double> rounds;
    for (int k = 0; k < 5; ++k) {
      std::vector<double> s = time_runs(worlds, sim, &sniffy, runs, temp);
      double total = 0;
      for (double x : s) total += x;
      rounds.push_back(runs * sim.run_length / total);
    }
    std::cout << "sniffy-bug:evolved: " << format_significant(median(rounds), 4)
              << " simulated s per wall s per core (median of 5 rounds of " << runs
              << " runs; rounds "
              << format_significant(*std::min_element(rounds.begin(), rounds.end()), 4) << " .. "
              << format_significant(*std::max_element(rounds.begin(), rounds.end()), 4)
              << "; goal >= 20000)\n";

    // exec: overhead. Runs of two lengths separate the per-step cost from the process start.
    int exec_runs = std::max(3, runs / 10);
    ControllerSpec ecoli = parse_controller_spec("ecoli");
    ControllerSpec external = parse_controller_spec("exec:" + exec);
    SimOptions shorter = sim;
    shorter.run_length = 20;
    double long_steps = sim.run_length / sim.dt, short_steps = shorter.run_length / sim.dt;
    double builtin_long = median(time_runs(worlds, sim, &ecoli, exec_runs, temp));
    double piped_long = median(time_runs(worlds, sim, &external, exec_runs, temp));
    double piped_short = median(time_runs(worlds, shorter, &external, exec_runs, temp));
    double per_step = (piped_long - piped_short) / (long_steps - short_steps);
    double start = piped_short - per_step * short_steps;
    std::cout << "exec:" << exec << ": " << format_significant(per_step * 1e6, 3)
              << " us per step (3 agents; the JSON messages both ways, the pipe round trip and the "
                 "controller's own work) against "
              << format_significant(builtin_long / long_steps * 1e6, 3)
              << " us per step for the whole simulation with the ecoli built-in; process start "
              << format_significant(start * 1e3, 3) << " ms per run (medians of " << exec_runs
              << " runs of 100 s and of 20 s)\n";

    if (!lib.empty()) {
      // lib: in its host process, messages through shared memory (the default) or the pipes
      // (AUTOGDM_PLUGIN_PIPES=1), against the same library called in this process
      // (--lib-isolation none): the runs are the same, so the differences are the isolation's.
      // Interleaved rounds; runs of two lengths separate the per-step cost from the host start.
      ControllerSpec plugin = parse_controller_spec("lib:" + lib);
      int lib_runs = std::max(5, runs / 4);
      // Runs of 1000 s and 100 s: a step costs about a microsecond, so the host start (about
      // 10 ms, varying by a millisecond) must not swamp the difference.
      SimOptions lib_long = sim, lib_short = sim;
      lib_long.run_length = 1000;
      lib_short.run_length = 100;
      const double lib_long_steps = lib_long.run_length / sim.dt;
      const double lib_short_steps = lib_short.run_length / sim.dt;
      RunContext in_process;
      in_process.lib_in_process = true;
      time_runs(worlds, sim, &plugin, 2, temp);  // warm-up
      struct Way {
        const char* name;
        const char* pipes;  // AUTOGDM_PLUGIN_PIPES
        bool in_process;
        std::vector<double> l, s;
      };
      std::vector<Way> ways = {{"shared memory", "0", false, {}, {}},
                               {"pipes", "1", false, {}, {}},
                               {"in process", "0", true, {}, {}}};
      for (int k = 0; k < 3; ++k) {
        for (Way& w : ways) {
          setenv("AUTOGDM_PLUGIN_PIPES", w.pipes, 1);
          const RunContext* c = w.in_process ? &in_process : nullptr;
          w.l.push_back(median(time_runs(worlds, lib_long, &plugin, lib_runs, temp, nullptr, c)));
          w.s.push_back(median(time_runs(worlds, lib_short, &plugin, lib_runs, temp, nullptr, c)));
        }
      }
      unsetenv("AUTOGDM_PLUGIN_PIPES");
      auto slope = [&](const Way& w) {
        return (median(w.l) - median(w.s)) / (lib_long_steps - lib_short_steps);
      };
      auto start_of = [&](const Way& w) { return median(w.s) - slope(w) * lib_short_steps; };
      const Way& direct = ways[2];
      for (size_t i = 0; i < 2; ++i) {
        std::cout << "lib:" << fs::path(lib).filename().string() << " in its host process ("
                  << ways[i].name
                  << "): " << format_significant((slope(ways[i]) - slope(direct)) * 1e6, 3)
                  << " us per step more than the same library called in this process ("
                  << format_significant(slope(direct) * 1e6, 3)
                  << " us per step for the whole simulation); host start "
                  << format_significant((start_of(ways[i]) - start_of(direct)) * 1e3, 3)
                  << " ms per run (medians of 3 interleaved rounds of " << lib_runs
                  << " runs of 1000 s and of 100 s)\n";
      }
    }

    if (!py.empty()) {
      // py: in-process Python. Medians of interleaved rounds, so both see the same machine.
      ControllerSpec python = parse_controller_spec("py:" + py);
      fs::path null_file = temp / "null_controller.py";
      std::ofstream(null_file) << "import numpy as np\n\nclass Null:\n"
                                  "    def begin(self, info):\n"
                                  "        self.out = np.zeros((info['agents'], 2))\n\n"
                                  "    def step(self, obs):\n        return self.out\n";
      ControllerSpec null_py = parse_controller_spec("py:" + null_file.string());
      int py_runs = std::max(5, runs / 4);
      std::vector<std::string> builtin_results, python_results;
      time_runs(worlds, sim, &python, 2, temp);  // warm-up: imports, caches
      std::vector<double> b, p, n, z;
      for (int k = 0; k < 3; ++k) {
        builtin_results.clear();
        python_results.clear();
        b.push_back(median(time_runs(worlds, sim, &ecoli, py_runs, temp, &builtin_results)));
        p.push_back(median(time_runs(worlds, sim, &python, py_runs, temp, &python_results)));
        n.push_back(median(time_runs(worlds, sim, &null_py, py_runs, temp)));
        z.push_back(median(time_runs(worlds, sim, nullptr, py_runs, temp)));
      }
      size_t same = 0;
      for (size_t r = 0; r < builtin_results.size(); ++r)
        same += builtin_results[r] == python_results[r];
      double us = 1e6 / long_steps;
      std::cout
          << "py:" << py << ": " << format_significant((median(p) - median(b)) * us, 3)
          << " us per step more than the ecoli built-in (" << format_significant(median(b) * us, 3)
          << " us per step for the whole simulation), Python's own work included; runs equal "
             "to the built-in's: "
          << same << " of " << builtin_results.size() << "\n"
          << "py: interface alone (a controller returning one zero array): "
          << format_significant((median(n) - median(z)) * us, 3)
          << " us per step more than a C++ controller that does nothing (medians of 3 interleaved "
             "rounds of "
          << py_runs << " runs of 100 s)\n";
    }
    fs::remove_all(temp);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "bench-sim: " << e.what() << '\n';
    return 1;
  }
}
