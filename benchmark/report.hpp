#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "bench_runner.hpp"
#include "statistics.hpp"

namespace autogdm {

// The metrics of a run, as the paper defines them plus collisions and path efficiency.
struct Metric {
  std::string key;    // summary.json key
  std::string title;  // table heading
  std::string unit;
  bool higher_is_better = true;
  double (*of)(const RunResult&);
};
const std::vector<Metric>& run_metrics();

struct ControllerSummary {
  std::string label;
  int runs = 0, completed = 0;
  std::vector<Estimate> metrics;  // in run_metrics() order, over completed runs
  std::vector<std::pair<std::string, std::string>> failures;  // "env r", reason
  double mean_wall_seconds = 0;
};

struct Comparison {
  std::string a, b, metric;
  double mean_difference = 0;  // a - b over the runs both completed
  double p_value = 1;
  int pairs = 0;
};

struct Summary {
  std::vector<ControllerSummary> controllers;
  std::vector<Comparison> comparisons;
};

Summary summarize(const BenchResults& results, int resamples, uint64_t seed);

// runs.csv, summary.json, summary.md and metrics.png in `out`; all written atomically.
void write_report(const std::filesystem::path& out, const BenchResults& results,
                  const Summary& summary, const Json& options);

// The paper's Table II layout with intervals, as in summary.md.
std::string score_table(const Summary& summary);

// trajectories/LABEL/ENV-r0.png: the tracks of repeat 0 over the time-averaged gas map.
void write_trajectory_plots(const std::filesystem::path& out, const World& world,
                            size_t environment, const BenchResults& results);

}  // namespace autogdm
