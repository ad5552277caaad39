// autogdm bench: scores gas-source-localization controllers on gas tensors (docs/benchmark.md).
#include <signal.h>

#include <iostream>

#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "bench_runner.hpp"
#include "controllers/builtin.hpp"
#include "report.hpp"

namespace {

using namespace autogdm;

void declare(OptionSet& o) {
  o.declare({"dataset", "a dataset folder (environment folders holding gas.h5) or one environment",
             std::string(), false, false, false});
  o.declare({"controller",
             "controller to score; repeat for several: NAME[:PRESET][:PARAMS.json], "
             "lib:PATH.so[:PARAMS.json], exec:COMMAND, each optionally LABEL=...",
             StringList{}});
  o.declare({"out", "report folder (runs.csv, summary.json, summary.md, PNG plots)", std::string(),
             false, false, false});
  o.declare({"list", "list the built-in controllers and their parameters, then exit", false, false,
             false, false});
  o.declare({"repeats", "runs per environment and controller (fresh spawns each)", 10LL});
  o.declare({"agents", "agents per run", 3LL});
  o.declare({"run_length", "seconds per run", 100.0});
  o.declare({"dt", "seconds per control step", 0.1});
  o.declare({"speed", "desired (and largest) speed, m/s", 0.5});
  o.declare(
      {"success_radius", "an agent this close to the source (horizontally) has found it, m", 1.5});
  o.declare({"flight_height", "metres; negative: the source's height", -1.0});
  o.declare({"laser_range", "laser ranger reach, m", 4.0});
  o.declare({"velocity_gain", "P gain of the velocity controller, 1/s", 5.0});
  o.declare({"gas_update", "seconds between gas (and wind) reading updates; 0: every step", 1.0});
  o.declare({"gas_time", "hold (the frame at or before t) or linear (between frames)",
             std::string("hold")});
  o.declare(
      {"gas_start", "gas time at the start of a run, s (later than the last frame holds it)", 0.0});
  o.declare({"anemometer", "give controllers the wind at their position (from wind.h5)", true});
  o.declare({"range_noise", "standard deviation of relative positions between agents, m", 0.0});
  o.declare({"spawn_clearance", "least distance from a spawn to a wall, m", 0.5});
  o.declare({"spawn_min_source", "least distance from a spawn to the source, m", 3.0});
  o.declare({"seed", "seed of spawns, headings and controllers' random draws", 1LL});
  o.declare(
      {"bootstrap", "bootstrap resamples for intervals and p-values (the paper: 100000)", 10000LL});
  o.declare({"step_timeout", "plug-ins: seconds a step may take", 1.0});
  o.declare({"run_timeout", "plug-ins: seconds a whole run may take", 600.0});
  o.declare(
      {"start_timeout", "exec: plug-ins: seconds to start and answer the begin message", 20.0});
  o.declare({"plot_runs", "trajectory plots of repeat 0 for this many environments", 3LL});
  o.declare({"threads", "worker threads; 0 = all cores (results are the same for any count)", 0LL,
             false, false, false});
  o.declare({"quiet", "no progress on stderr", false, false, false, false});
}

void list_controllers() {
  for (const BuiltinController& c : builtin_controllers()) {
    std::cout << c.name << ": " << c.summary << "\n  source: " << c.source << "\n";
    if (!c.presets.empty()) {
      std::cout << "  presets:";
      for (const auto& [name, values] : c.presets) std::cout << ' ' << name;
      std::cout << '\n';
    }
    for (const ParamSpec& p : c.params) {
      std::cout << "  " << p.name << " = " << format_number(p.default_value) << "  ["
                << format_number(p.min) << ", " << format_number(p.max) << "]"
                << (p.evolve ? "" : " (not evolved)") << "  " << p.help << '\n';
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  // A plug-in process that dies must not take the benchmark with it through a broken pipe.
  signal(SIGPIPE, SIG_IGN);
  OptionSet o("bench");
  try {
    declare(o);
    if (!o.parse_command_line(argc, argv,
                              "autogdm bench: score gas-source-localization controllers on gas "
                              "tensors (a dataset or one environment)"))
      return 0;
    if (o.get<bool>("list")) {
      list_controllers();
      return 0;
    }
    for (const char* name : {"dataset", "out"})
      if (o.get<std::string>(name).empty()) throw Error(std::string("--") + name + " is required");
    if (o.get<StringList>("controller").items.empty())
      throw Error("--controller is required (autogdm bench --list shows the built-ins)");
    std::string gas_time = o.get<std::string>("gas_time");
    if (gas_time != "hold" && gas_time != "linear")
      throw Error("--gas-time must be hold or linear, not '" + gas_time + "'");
    BenchConfig c;
    c.dataset = o.get<std::string>("dataset");
    c.out = o.get<std::string>("out");
    c.controllers = o.get<StringList>("controller").items;
    c.repeats = int(o.get<long long>("repeats"));
    c.seed = uint64_t(o.get<long long>("seed"));
    c.threads = int(o.get<long long>("threads"));
    c.plot_runs = int(o.get<long long>("plot_runs"));
    c.quiet = o.get<bool>("quiet");
    SimOptions& s = c.sim;
    s.agents = int(o.get<long long>("agents"));
    s.run_length = o.get<double>("run_length");
    s.dt = o.get<double>("dt");
    s.speed = o.get<double>("speed");
    s.success_radius = o.get<double>("success_radius");
    s.laser_range = o.get<double>("laser_range");
    s.velocity_gain = o.get<double>("velocity_gain");
    s.gas_update = o.get<double>("gas_update");
    s.gas_linear = gas_time == "linear";
    s.gas_start = o.get<double>("gas_start");
    s.range_noise = o.get<double>("range_noise");
    s.spawn_clearance = o.get<double>("spawn_clearance");
    s.spawn_min_source = o.get<double>("spawn_min_source");
    c.world.flight_height = o.get<double>("flight_height");
    c.world.anemometer = o.get<bool>("anemometer");
    c.limits.step_timeout = o.get<double>("step_timeout");
    c.limits.run_timeout = o.get<double>("run_timeout");
    c.limits.start_timeout = o.get<double>("start_timeout");
    if (c.repeats < 1 || s.agents < 1) throw Error("--repeats and --agents must be at least 1");
    if (!(s.dt > 0) || !(s.run_length >= s.dt) || !(s.speed > 0) || !(s.success_radius > 0))
      throw Error(
          "--dt, --run-length, --speed and --success-radius must be positive (run length >= dt)");
    if (!(c.limits.step_timeout > 0) || !(c.limits.run_timeout > 0) ||
        !(c.limits.start_timeout > 0))
      throw Error("--step-timeout, --run-timeout and --start-timeout must be positive");
    int resamples = int(o.get<long long>("bootstrap"));

    BenchResults results = run_benchmark(c, [&](const World& w, size_t e, const BenchResults& r) {
      if (int(e) < c.plot_runs) write_trajectory_plots(c.out, w, e, r);
    });
    Summary summary = summarize(results, resamples, c.seed);
    write_report(c.out, results, summary, o.to_json());
    std::cout << score_table(summary);
    int failed = 0;
    for (const ControllerSummary& cs : summary.controllers) failed += cs.runs - cs.completed;
    std::cerr << "bench: " << results.environments.size() << " environments, "
              << results.controllers.size() << " controllers, " << c.repeats << " repeats in "
              << format_significant(results.wall_seconds, 3) << " s; report in " << c.out.string()
              << '\n';
    if (failed) {
      std::cerr << "bench: " << failed << " runs failed; reasons in "
                << (c.out / "summary.md").string() << '\n';
      return 3;
    }
    return 0;
  } catch (const Error& e) {
    std::cerr << "autogdm bench: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "autogdm bench: unexpected error: " << e.what() << '\n';
    return 1;
  }
}
