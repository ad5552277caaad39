#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "controller_spec.hpp"
#include "sim/simulator.hpp"
#include "sim/world.hpp"

namespace autogdm {

struct BenchConfig {
  std::filesystem::path dataset;  // a dataset folder or one environment folder
  std::filesystem::path out;
  std::vector<std::string> controllers;
  int repeats = 10;
  uint64_t seed = 1;
  int threads = 0;
  SimOptions sim;
  WorldOptions world;
  RunContext limits;
  int plot_runs = 3;             // record tracks of repeat 0 in the first plot_runs environments
  std::string tracks = "plots";  // "plots": those only; "all": every run's (tracks.csv)
  double track_dt = 0.2;         // seconds between track points
  bool quiet = false;
};

struct EnvironmentInfo {
  std::string name;
  std::filesystem::path path;
  std::string gas_sha256;
  Vec2 source;
  double flight_height = 0;
  std::string failure;  // set when it could not be loaded or spawned in: all its runs fail
};

struct BenchResults {
  std::vector<ControllerSpec> controllers;
  std::vector<EnvironmentInfo> environments;
  int repeats = 0;
  double success_radius = 1.5;
  // runs[c][e * repeats + r]
  std::vector<std::vector<RunResult>> runs;
  double wall_seconds = 0;
  // Whether every gas.h5 and wind.h5 was checked against the dataset manifest's SHA-256 before
  // and after the runs (false for a folder without a manifest, or one environment).
  bool dataset_verified = false;
  // Per controller: why its scores rest on trust (it ran unconfined, or the confinement was
  // incomplete); empty when confined or built in. Leaderboards refuse such scores unless told.
  std::vector<std::string> trusted;
};

// The environment folders of a dataset: PATH itself when it holds gas.h5, else its sub-folders
// holding one, sorted by name. Throws naming PATH when there is none.
std::vector<std::filesystem::path> find_environments(const std::filesystem::path& dataset);

// Seeds: spawns depend on (seed, environment name, repeat) only, so every controller starts from
// the same places whatever the dataset's order or the thread count.
uint64_t spawn_seed(uint64_t seed, const std::string& environment, int repeat);

// Runs every controller on every (environment, repeat). Environments go one at a time (its gas
// slice in memory), their runs in parallel. Progress on stderr.
// One run of a controller on a world from the given spawns, simulated in this process (plug-ins
// answer from their own processes). A misbehaving controller gives a failed RunResult.
RunResult run_controller(const ControllerSpec& spec, const World& world, const SimOptions& sim,
                         const std::vector<Spawn>& spawns, uint64_t controller_seed,
                         const RunContext& context);

// after_environment is called with each loaded environment once its runs are done (for plots).
BenchResults run_benchmark(const BenchConfig& config,
                           const std::function<void(const World&, size_t environment,
                                                    const BenchResults&)>& after_environment = {});

}  // namespace autogdm
