#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "bench_runner.hpp"
#include "report/statistics.hpp"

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
  int counted = 0;
  std::string trusted;  // why its scores rest on trust (BenchResults::trusted)                //
                        // runs in the metrics: all but those of unloadable environments
  std::vector<Estimate> metrics;  // in run_metrics() order, over every counted run (failed: misses)
  std::vector<std::pair<std::string, std::string>> failures;  // "env r", reason
  double mean_wall_seconds = 0;
};

struct Comparison {
  std::string a, b, metric;
  double mean_difference = 0;  // a - b over every pair of counted runs
  double p_value = 1;
  int pairs = 0;
};

struct Summary {
  std::vector<ControllerSummary> controllers;
  std::vector<Comparison> comparisons;
};

Summary summarize(const BenchResults& results, int resamples, uint64_t seed);

// A report folder that appears whole or not at all. It locks OUT (a lock file beside it, so a
// second bench on the same --out stops at once), and everything goes into a fresh staging folder
// beside OUT (whatever a plug-in or anyone put into OUT meanwhile is not in it); commit() swaps
// it into place in one rename and removes the previous report. Destroyed uncommitted (an error,
// Ctrl-C), the staging folder goes and the previous report stays. An OUT that exists and is not
// a bench report (no summary.json) is refused: it is not ours to replace.
class ReportFolder {
 public:
  explicit ReportFolder(const std::filesystem::path& out);
  ~ReportFolder();
  ReportFolder(const ReportFolder&) = delete;
  ReportFolder& operator=(const ReportFolder&) = delete;
  const std::filesystem::path& staging() const { return staging_; }
  // `text` with the staging folder's path replaced by OUT's (for messages that name logs).
  std::string final_text(const std::string& text) const;
  void commit();

 private:
  std::filesystem::path out_, staging_;
  int lock_fd_ = -1;
  bool committed_ = false;
};

// runs.csv, summary.json, summary.md and metrics.png in `out`; all written atomically.
void write_report(const std::filesystem::path& out, const BenchResults& results,
                  const Summary& summary, const Json& options);

// The runs of a report folder (its runs.json, with summary.json's options in *options), to merge
// reports; controllers come back as recorded descriptions. Throws naming the file.
BenchResults read_report_runs(const std::filesystem::path& report, Json* options);

// leaderboard.md and leaderboard.png in `out`: controllers ranked by success (then average
// distance), with 95 % intervals and the paired p-value against the next one down; the suite and
// version named at the top.
// A test split's leaderboard shows the dev split's success (`dev`) beside its own.
void write_leaderboard(const std::filesystem::path& out, const Summary& summary,
                       const Json& options, const Summary* dev = nullptr);

// autogdm bench merge R1 R2 ... --out L: one leaderboard from reports of the same suite version
// (same environments, repeats and seed); a controller label in two reports, reports of other
// suites, versions or protocols, and (unless allow_trusted) controllers that ran unconfined are
// refused before anything is written.
void merge_reports(const std::vector<std::filesystem::path>& reports,
                   const std::filesystem::path& out, int resamples, bool allow_trusted = false);

// The paper's Table II layout with intervals, as in summary.md.
std::string score_table(const Summary& summary);

// trajectories/LABEL/ENV-r0.png: the tracks of repeat 0 over the time-averaged gas map.
void write_trajectory_plots(const std::filesystem::path& out, const World& world,
                            size_t environment, const BenchResults& results);

}  // namespace autogdm
