// autogdm bench: scores gas-source-localization controllers on gas tensors (docs/benchmark.md).
#include <signal.h>
#include <sys/prctl.h>

#include <iostream>

#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/option_binding.hpp"
#include "bench_runner.hpp"
#include "controllers/builtin.hpp"
#include "report/report.hpp"
#include "sim/sim_options.hpp"
#include "suite.hpp"

namespace {

using namespace autogdm;

// What one bench command asks for: the benchmark's configuration and what to do around it.
struct BenchSettings {
  BenchConfig config;
  StringList controllers;
  bool list = false, list_suites = false;
  std::string suite, suite_dir, suite_data;
  bool allow_trusted = false;
  int suite_jobs = 1, bootstrap = 10000;
  long long test_seed = -1;
};
using Binding = OptionBinding<BenchSettings>;

template <class M>
auto config(M BenchConfig::*m) {
  return [m](BenchSettings & s) -> auto& {
    return s.config.*m;
  };
}

// The options before the simulation protocol's (in --help order).
void bind_what(Binding& b) {
  b.add({"dataset", "a dataset folder (environment folders holding gas.h5) or one environment",
         std::string(), false, false, false},
        config(&BenchConfig::dataset));
  b.add({"controller",
         "controller to score; repeat for several: NAME[:PRESET][:PARAMS.json], "
         "lib:PATH.so[:PARAMS.json], exec:COMMAND, each optionally LABEL=...",
         StringList{}},
        &BenchSettings::controllers);
  b.add({"out", "report folder (runs.csv, summary.json, summary.md, PNG plots)", std::string(),
         false, false, false},
        config(&BenchConfig::out));
  b.add({"list", "list the built-in controllers and their parameters, then exit", false, false,
         false, false},
        &BenchSettings::list);
  b.add({"suite",
         "a named benchmark suite (or a suite .yaml): its dataset (built the first time) and "
         "protocol; --list-suites shows them",
         std::string()},
        &BenchSettings::suite);
  b.add({"suite_dir", "where suites' datasets are built and kept; empty: ~/.cache/autogdm/suites",
         std::string()},
        &BenchSettings::suite_dir);
  b.add({"suite_data",
         "with --suite: score this dataset folder, or the archive autogdm dataset publish wrote, "
         "as the suite's split (the test split with --test-seed, else the dev split) instead of "
         "building it; it must verify, follow the suite's recipe and equal its published data",
         std::string()},
        &BenchSettings::suite_data);
  b.add({"suite_jobs",
         "environments built at once when a suite's dataset is built (autogdm dataset build "
         "--jobs; each solve runs the recipe's CFD processes); the dataset is the same for any "
         "count",
         1LL, false, false, false},
        &BenchSettings::suite_jobs, Bounds::at_least(1).at_most(256));
  b.add({"list_suites", "list the benchmark suites, then exit", false, false, false, false},
        &BenchSettings::list_suites);
  b.add({"test_seed",
         "with --suite: score on a held-out test split drawn from dataset seed N (built the "
         "first time), and on the dev split for dev/; the leaderboard ranks on test with dev "
         "beside; -1: the dev split only",
         -1LL, false, false, false},
        &BenchSettings::test_seed, Bounds::at_least(-1).at_most(4294967295.0));
  b.add({"allow_trusted",
         "with --suite: write the leaderboard even for controllers that ran unconfined "
         "(--lib-isolation none, --py-isolation none, or a machine without the confinement); "
         "they are marked trusted",
         false, false, false, false},
        &BenchSettings::allow_trusted);
  b.add({"repeats", "runs per environment and controller (fresh spawns each)", 10LL},
        config(&BenchConfig::repeats), Bounds::at_least(1).at_most(1000000));
}

// The options after it: seeds, statistics, what the report records, how it runs.
void bind_how(Binding& b) {
  b.add({"seed", "seed of spawns, headings and controllers' random draws", 1LL},
        config(&BenchConfig::seed), Bounds::any());
  b.add(
      {"bootstrap", "bootstrap resamples for intervals and p-values (the paper: 100000)", 10000LL},
      &BenchSettings::bootstrap, Bounds::at_least(10).at_most(10000000));
  b.add({"plot_runs", "trajectory plots of repeat 0 for this many environments", 3LL},
        config(&BenchConfig::plot_runs), Bounds::at_least(0).at_most(10000));
  b.add_choice(
      {"tracks", "plots (tracks of the plotted runs only) or all (every run's, in tracks.csv)",
       std::string("plots")},
      config(&BenchConfig::tracks), {"plots", "all"});
  b.add({"track_dt", "seconds between recorded track points", 0.2}, config(&BenchConfig::track_dt),
        Bounds::above(0).at_most(10000));
  b.add({"threads", "worker threads; 0 = all cores (results are the same for any count)", 0LL,
         false, false, false},
        config(&BenchConfig::threads), Bounds::at_least(0).at_most(1024));
  b.add({"quiet", "no progress on stderr", false, false, false, false},
        config(&BenchConfig::quiet));
}

void bind(Binding& b) {
  bind_what(b);
  bind_how(b);
}

void declare(OptionSet& o) {
  Binding::declare(o, bind_what);
  declare_sim_options(o);
  Binding::declare(o, bind_how);
}

void list_controllers() {
  for (const BuiltinController& c : builtin_controllers()) {
    std::cout << c.name << ": " << c.summary << "\n  source: " << c.source
              << "\n  tuned on: " << c.tuned_on << "\n";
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
  bool allow_trusted = false;
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--allow-trusted") {
      allow_trusted = true;
    } else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--bootstrap" && i + 1 < argc) {
      resamples = std::atoi(argv[++i]);
    } else if (a == "-h" || a == "--help") {
      std::cout << "autogdm bench merge R1 R2 ... --out L [--bootstrap 10000] [--allow-trusted]: "
                   "one leaderboard (leaderboard.md, leaderboard.png, and the usual report) from "
                   "reports of the same suite version; controllers that ran unconfined are "
                   "refused unless --allow-trusted\n";
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      throw Error("bench merge: unknown option " + a);
    } else {
      reports.emplace_back(a);
    }
  }
  if (out.empty()) throw Error("bench merge: --out is required");
  if (resamples < 10) throw Error("bench merge: --bootstrap must be at least 10");
  ReportFolder folder(out);
  merge_reports(reports, folder.staging(), resamples, allow_trusted);
  folder.commit();
  std::cerr << "bench merge: " << reports.size() << " reports; leaderboard in "
            << (out / "leaderboard.md").string() << '\n';
  return 0;
}

int main(int argc, char** argv) {
  // Not dumpable: no process of the same user (a plug-in's among them) may open this one's
  // /proc/PID/mem or ptrace it; plug-ins are confined besides (docs/plugins.md).
  prctl(PR_SET_DUMPABLE, 0, 0, 0, 0);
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
    BenchSettings settings = Binding::read(o, bind);
    if (settings.list) {
      list_controllers();
      return 0;
    }
    if (settings.list_suites) {
      for (const Suite& s : list_suites())
        std::cout << s.name << " (version " << s.version << "): " << s.description << "\n  "
                  << s.file.string() << "\n";
      return 0;
    }
    Json suite_record;
    if (!settings.suite.empty()) {
      if (!settings.config.dataset.empty())
        throw Error("--dataset and --suite exclude each other: a suite brings its own dataset");
      if (settings.config.out.empty()) throw Error("--out is required");
      if (settings.controllers.items.empty())
        throw Error("--controller is required (autogdm bench --list shows the built-ins)");
      Suite suite = load_suite(settings.suite);
      apply_suite_protocol(suite, o);
      // Scores meant for a leaderboard: py: classes confined, unless the user says otherwise.
      if (o.source("py_isolation") == OptionSource::kDefault)
        o.set_text("py_isolation", "host", OptionSource::kConfig);
      sim_options(o);  // the protocol's values checked before any environment is built
      std::filesystem::path root = settings.suite_dir.empty()
                                       ? default_suite_root()
                                       : std::filesystem::path(settings.suite_dir);
      const long long test_seed = settings.test_seed;
      const bool given = !settings.suite_data.empty();
      std::filesystem::path dir =
          given && test_seed < 0
              ? use_suite_data(suite, root, settings.suite_data, -1, settings.config.quiet)
              : ensure_suite_dataset(suite, root, settings.config.quiet, settings.suite_jobs);
      std::filesystem::path scored = dir;
      if (test_seed >= 0)
        scored = given ? use_suite_data(suite, root, settings.suite_data, test_seed,
                                        settings.config.quiet)
                       : ensure_suite_dataset(suite, root, settings.config.quiet,
                                              settings.suite_jobs, test_seed);
      o.set("dataset", scored.string(), OptionSource::kConfig);
      suite_record = {{"name", suite.name},
                      {"version", suite.version},
                      {"file", suite.file.string()},
                      {"sha256", suite.sha256},
                      {"split", test_seed >= 0 ? "test" : "dev"},
                      {"dataset", scored.string()}};
      if (test_seed >= 0) {
        suite_record["test_seed"] = test_seed;
        suite_record["dev_dataset"] = dir.string();
      }
      // Whether the data equal the suite's published data, array for array.
      const std::string split = test_seed >= 0 ? "test-" + std::to_string(test_seed) : "dev";
      suite_record["data"] = compare_with_published(suite, split, scored, settings.config.quiet);
      if (test_seed >= 0)
        suite_record["dev_data"] = compare_with_published(suite, "dev", dir, settings.config.quiet);
      settings = Binding::read(o, bind);  // with the suite's protocol and dataset
    } else if (settings.test_seed >= 0) {
      throw Error("--test-seed draws a suite's test split: it needs --suite");
    } else if (!settings.suite_data.empty()) {
      throw Error("--suite-data is a suite's data: it needs --suite (else --dataset)");
    }
    BenchConfig& c = settings.config;
    if (c.dataset.empty()) throw Error("--dataset is required");
    if (c.out.empty()) throw Error("--out is required");
    c.controllers = settings.controllers.items;
    if (c.controllers.empty())
      throw Error("--controller is required (autogdm bench --list shows the built-ins)");
    apply_rules(o);
    SimProtocol protocol = sim_protocol(o);
    c.sim = protocol.sim;
    c.world = protocol.world;
    c.limits = protocol.limits;
    if (c.sim.run_length / c.track_dt > 1e6)
      throw Error("--track-dt " + format_number(c.track_dt) + " s records " +
                  format_significant(c.sim.run_length / c.track_dt, 3) +
                  " points per agent and run; at most 1e6 (a larger --track-dt)");
    int resamples = settings.bootstrap;

    // Everything into a staging folder, swapped into place at the end (ReportFolder).
    ReportFolder folder(c.out);
    const std::filesystem::path report_dir = c.out;
    c.out = folder.staging();
    BenchResults results = run_benchmark(c, [&](const World& w, size_t e, const BenchResults& r) {
      if (int(e) < c.plot_runs) write_trajectory_plots(c.out, w, e, r);
    });
    // Failure messages name logs by where they will be, not in the staging folder.
    auto name_final_paths = [&](BenchResults& r) {
      for (auto& runs : r.runs)
        for (RunResult& run : runs) run.failure = folder.final_text(run.failure);
    };
    name_final_paths(results);
    Summary summary = summarize(results, resamples, c.seed);
    Json options = o.to_json();
    if (!suite_record.is_null()) options["suite"] = suite_record;
    write_report(c.out, results, summary, options);
    // A test split's report carries the dev split's in dev/, scored the same way.
    Summary dev_summary;
    const bool with_dev = !suite_record.is_null() && suite_record["split"] == "test";
    if (with_dev) {
      if (!c.quiet) std::cerr << "bench: the dev split, for dev/ and the leaderboard\n";
      BenchConfig dev = c;
      dev.dataset = suite_record["dev_dataset"].get<std::string>();
      dev.out = c.out / "dev";
      dev.plot_runs = 0;
      BenchResults dev_results = run_benchmark(dev, {});
      name_final_paths(dev_results);
      dev_summary = summarize(dev_results, resamples, c.seed);
      Json dev_options = options;
      dev_options["suite"]["split"] = "dev";
      dev_options["suite"]["dataset"] = dev.dataset.string();
      dev_options["suite"]["data"] = dev_options["suite"]["dev_data"];
      for (const char* key : {"test_seed", "dev_dataset", "dev_data"})
        dev_options["suite"].erase(key);
      write_report(dev.out, dev_results, dev_summary, dev_options);
    }
    if (!suite_record.is_null()) {
      std::string unconfined;
      for (const ControllerSummary& cs : summary.controllers)
        if (!cs.trusted.empty())
          unconfined += (unconfined.empty() ? "" : "; ") + cs.label + ": " + cs.trusted;
      if (!unconfined.empty() && !settings.allow_trusted) {
        folder.commit();
        std::cout << score_table(summary);
        std::cerr << "autogdm bench: no leaderboard: " << unconfined
                  << " (a leaderboard takes confined scores only; --allow-trusted marks them "
                     "and writes it); the report is in "
                  << report_dir.string() << '\n';
        return 1;
      }
      write_leaderboard(c.out, summary, options, with_dev ? &dev_summary : nullptr);
    }
    folder.commit();
    std::cout << score_table(summary);
    int failed = 0;
    for (const ControllerSummary& cs : summary.controllers) failed += cs.runs - cs.completed;
    std::cerr << "bench: " << results.environments.size() << " environments, "
              << results.controllers.size() << " controllers, " << c.repeats << " repeats in "
              << format_significant(results.wall_seconds, 3) << " s; report in "
              << report_dir.string() << '\n';
    if (failed) {
      std::cerr << "bench: " << failed << " runs failed; reasons in "
                << (report_dir / "summary.md").string() << '\n';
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
