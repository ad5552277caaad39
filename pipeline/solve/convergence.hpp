#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// When a steady solve may stop, judged on what the rest of the pipeline uses: the exported wind.
//
// Every `check_every` iterations the solver writes U; it is resampled on the export grid and
// compared with every field written over the last `window` iterations: the field change is the
// largest relative RMS
//   change = max_m sqrt( sum_free |u_n - u_m|^2 / sum_free |u_n|^2 ),  n - window <= m < n,
// so the field has stayed within it of its current value for `window` iterations (and a flow
// flapping with the window's period does not look still).
// Converged: the change is below `field_tolerance` and the initial residuals of the gated fields
// (p, Ux, Uy, k, epsilon; Uz is reported, not a gate: the vertical velocity of these 2.5-D rooms is
// tiny and its normalised residual says little) are below `residual`. Unsteady: from
// `unsteady_after` iterations on, a change that does not shrink (now above `decay` x its value
// `window` iterations before) at two checks in a row, while above the tolerance. The field is then
// averaged over `average_iterations` iterations, one snapshot per check, from the first of those
// two checks on (so only the rest of the window is run), and that mean is the result. Capped: the
// solver reached its last iteration with neither; the last field is the result.
struct ConvergenceSettings {
  int check_every = 25;
  int window = 50;
  double field_tolerance = 0.005;
  double residual = 1e-3;
  int max_iterations = 1000;
  int unsteady_after = 100;
  double decay = 0.85;
  int average_iterations = 100;
  bool average_unsteady = true;  // false: stop at the verdict, keep the last field
};

// The gated fields, in report order; Uz is reported alongside.
const std::vector<std::string>& gated_residual_fields();

class ConvergenceMonitor {
 public:
  ConvergenceMonitor(const ConvergenceSettings& settings, std::vector<uint8_t> free_mask);

  // One written field (export grid, 3 floats per cell) at `iteration` with that iteration's
  // initial residuals. Returns true when the solve may stop (converged or averaged).
  bool add(int iteration, std::vector<float> frame, const std::map<std::string, double>& residuals);
  // The solver ended by itself (at its last iteration): settles the verdict.
  void finish();

  // running, converged, averaging, unsteady or capped.
  const std::string& state() const { return state_; }
  bool done() const { return state_ == "converged" || state_ == "unsteady" || state_ == "capped"; }
  int iterations() const { return last_iteration_; }
  // The field to export: the last one, or the mean over the averaging window.
  const std::vector<float>& result() const;
  // Settings, verdict, the last check and the history of every check, for status.json.
  Json to_json() const;

 private:
  struct Check {
    int iteration = 0;
    double field_change = -1;  // -1 until `window` iterations of history exist
    std::map<std::string, double> residuals;
  };
  double change_against(const std::vector<float>& now, const std::vector<float>& before) const;
  bool residuals_below(const std::map<std::string, double>& residuals) const;
  double change_at(int iteration) const;  // -1 when that check has none
  void settle_average();

  ConvergenceSettings s_;
  std::vector<uint8_t> free_;
  std::map<int, std::vector<float>> recent_;  // frames still needed for the window
  std::vector<Check> history_;
  std::vector<std::vector<float>> averaged_;  // the snapshots of the averaging window
  std::vector<int> averaged_iterations_;
  std::vector<float> last_, mean_;
  int last_iteration_ = 0, average_start_ = -1, detected_at_ = -1, not_decaying_ = 0;
  double average_change_ = -1;
  std::string state_ = "running";
};

// A PNG of every check: the gated residuals, Uz and the field change on a log scale against
// the iteration, with the tolerances drawn in.
void plot_convergence(const std::filesystem::path& path, const Json& convergence);

}  // namespace autogdm
