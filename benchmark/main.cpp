// autogdm bench: scores gas-source-localization controllers on gas tensors (docs/benchmark.md).
#include <signal.h>

#include <iostream>

#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "bench_runner.hpp"
#include "controllers/builtin.hpp"
#include "report/report.hpp"
#include "sim/sim_options.hpp"
#include "suite.hpp"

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
  o.declare({"suite",
             "a named benchmark suite (or a suite .yaml): its dataset (built the first time) and "
             "protocol; --list-suites shows them",
             std::string()});
  o.declare({"suite_dir",
             "where suites' datasets are built and kept; empty: ~/.cache/autogdm/suites",
             std::string()});
  o.declare({"suite_jobs",
             "environments built at once when a suite's dataset is built (autogdm dataset build "
             "--jobs; each solve gets cores / jobs); the dataset is the same for any count",
             1LL, false, false, false},
            Bounds::at_least(1).at_most(256));
  o.declare({"list_suites", "list the benchmark suites, then exit", false, false, false, false});
  o.declare({"repeats", "runs per environment and controller (fresh spawns each)", 10LL},
            Bounds::at_least(1).at_most(1000000));
  declare_sim_options(o);
  o.declare({"seed", "seed of spawns, headings and controllers' random draws", 1LL}, Bounds::any());
  o.declare(
      {"bootstrap", "bootstrap resamples for intervals and p-values (the paper: 100000)", 10000LL},
      Bounds::at_least(10).at_most(10000000));
  o.declare({"plot_runs", "trajectory plots of repeat 0 for this many environments", 3LL},
            Bounds::at_least(0).at_most(10000));
  o.declare({"tracks",
             "plots (tracks of the plotted runs only) or all (every run's, in tracks.csv)",
             std::string("plots")});
  o.declare({"track_dt", "seconds between recorded track points", 0.2},
            Bounds::above(0).at_most(10000));
  o.declare({"threads", "worker threads; 0 = all cores (results are the same for any count)", 0LL,
             false, false, false},
            Bounds::at_least(0).at_most(1024));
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

// autogdm bench merge R1 R2 ... --out L [--bootstrap N]
int merge_main(int argc, char** argv) {
  std::vector<std::filesystem::path> reports;
  std::filesystem::path out;
  int resamples = 10000;
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--bootstrap" && i + 1 < argc) {
      resamples = std::atoi(argv[++i]);
    } else if (a == "-h" || a == "--help") {
      std::cout << "autogdm bench merge R1 R2 ... --out L [--bootstrap 10000]: one leaderboard "
                   "(leaderboard.md, leaderboard.png, and the usual report) from reports of the "
                   "same suite version\n";
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      throw Error("bench merge: unknown option " + a);
    } else {
      reports.emplace_back(a);
    }
  }
  if (out.empty()) throw Error("bench merge: --out is required");
  if (resamples < 10) throw Error("bench merge: --bootstrap must be at least 10");
  merge_reports(reports, out, resamples);
  std::cerr << "bench merge: " << reports.size() << " reports; leaderboard in "
            << (out / "leaderboard.md").string() << '\n';
  return 0;
}

int main(int argc, char** argv) {
  // A plug-in process that dies must not take the benchmark with it through a broken pipe.
  signal(SIGPIPE, SIG_IGN);
  if (argc > 1 && std::string(argv[1]) == "merge") {
    try {
      return merge_main(argc, argv);
    } catch (const std::exception& e) {
      std::cerr << "autogdm bench merge: " << e.what() << '\n';
      return 1;
    }
  }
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
    if (o.get<bool>("list_suites")) {
      for (const Suite& s : list_suites())
        std::cout << s.name << " (version " << s.version << "): " << s.description << "\n  "
                  << s.file.string() << "\n";
      return 0;
    }
    Json suite_record;
    if (!o.get<std::string>("suite").empty()) {
      if (!o.get<std::string>("dataset").empty())
        throw Error("--dataset and --suite exclude each other: a suite brings its own dataset");
      if (o.get<std::string>("out").empty()) throw Error("--out is required");
      if (o.get<StringList>("controller").items.empty())
        throw Error("--controller is required (autogdm bench --list shows the built-ins)");
      Suite suite = load_suite(o.get<std::string>("suite"));
      apply_suite_protocol(suite, o);
      sim_options(o);  // the protocol's values checked before any environment is built
      std::filesystem::path root = o.get<std::string>("suite_dir").empty()
                                       ? default_suite_root()
                                       : std::filesystem::path(o.get<std::string>("suite_dir"));
      std::filesystem::path dir = ensure_suite_dataset(suite, root, o.get<bool>("quiet"),
                                                       int(o.get<long long>("suite_jobs")));
      o.set("dataset", dir.string(), OptionSource::kConfig);
      suite_record = {{"name", suite.name},
                      {"version", suite.version},
                      {"file", suite.file.string()},
                      {"sha256", suite.sha256},
                      {"dataset", dir.string()}};
    }
    for (const char* name : {"dataset", "out"})
      if (o.get<std::string>(name).empty()) throw Error(std::string("--") + name + " is required");
    if (o.get<StringList>("controller").items.empty())
      throw Error("--controller is required (autogdm bench --list shows the built-ins)");
    BenchConfig c;
    c.dataset = o.get<std::string>("dataset");
    c.out = o.get<std::string>("out");
    c.controllers = o.get<StringList>("controller").items;
    c.repeats = int(o.get<long long>("repeats"));
    c.seed = uint64_t(o.get<long long>("seed"));
    c.threads = int(o.get<long long>("threads"));
    c.plot_runs = int(o.get<long long>("plot_runs"));
    c.tracks = o.get<std::string>("tracks");
    c.track_dt = o.get<double>("track_dt");
    if (c.tracks != "plots" && c.tracks != "all")
      throw Error("--tracks must be plots or all, not '" + c.tracks + "'");
    if (o.get<double>("run_length") / c.track_dt > 1e6)
      throw Error("--track-dt " + format_number(c.track_dt) + " s records " +
                  format_significant(o.get<double>("run_length") / c.track_dt, 3) +
                  " points per agent and run; at most 1e6 (a larger --track-dt)");
    c.quiet = o.get<bool>("quiet");
    apply_rules(o);
    c.sim = sim_options(o);
    c.world = world_options(o);
    c.limits = run_limits(o);
    int resamples = int(o.get<long long>("bootstrap"));

    BenchResults results = run_benchmark(c, [&](const World& w, size_t e, const BenchResults& r) {
      if (int(e) < c.plot_runs) write_trajectory_plots(c.out, w, e, r);
    });
    Summary summary = summarize(results, resamples, c.seed);
    Json options = o.to_json();
    if (!suite_record.is_null()) options["suite"] = suite_record;
    write_report(c.out, results, summary, options);
    if (!suite_record.is_null()) write_leaderboard(c.out, summary, options);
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
