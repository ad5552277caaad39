#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// A solver step that failed in a known way. The solve stage records `kind` in status.json and
// tries the next boundary pair when it is "diverged".
struct SolverFailure {
  std::string kind;  // mesh_failed, diverged, timed_out, failed
  std::string reason;
};

// The mesh's cells, in the back-end's order.
struct MeshCells {
  std::vector<std::array<double, 3>> centres;  // m
  std::vector<double> volumes;                 // m^3
};
using CellVelocity = std::vector<std::array<double, 3>>;  // m/s, one per mesh cell
struct VelocityFrame {
  double time = 0;  // s; 0 for a steady flow
  CellVelocity velocity;
};

// How the back-end solves, in its terms where they have no neutral name (`application`).
struct SolverSettings {
  std::string application = "simpleFoam";  // steady (simpleFoam) or transient (pimpleFoam)
  bool steady = true;
  std::string convection = "upwind";
  int iterations = 1000;  // steady: most iterations
  double residual = 1e-3;
  int monitor_every = 0;  // steady: iterations between snapshots handed to the watcher
  double relax_u = 0.9, relax_turbulence = 0.7, p_rel_tol = 0.2;
  bool potential_init = false;  // start from a potential flow
  double end_time = 10, write_interval = 1, delta_t = 0.01, max_courant = 5;  // transient
  bool adjust_time_step = true;
  int processors = 1;
  double step_budget_s = 600;  // each step is killed past it (SolverFailure timed_out)
};

struct SolverRun {
  int iterations = 0;
  double final_residual = 0;  // the largest initial residual of the last iteration
};

// Flow through two boundaries, m^3/s, positive out of the domain.
struct FlowRates {
  double inlet = 0, outlet = 0;
};

// One run of a CFD back-end on a working copy of the case stage's case: prepare -> mesh ->
// solve -> export, each step with a wall-time budget and typed failures (SolverFailure; Error
// for anything else). The solve stage drives it and knows none of the back-end's files or
// programs; a second back-end is one class implementing this (solver-adapters/README.md).
class SolverBackend {
 public:
  virtual ~SolverBackend() = default;
  // The wind's solver record: {"name", "version", "application"}.
  virtual Json describe() const = 0;
  // Every step run so far: [{"step", "seconds", "exit_code", "signal"}].
  virtual const Json& steps() const = 0;
  // Writes the working case: a copy of the case stage's case folder, or, for another boundary
  // pair, the case the case stage described for it (`alternative`, its "backend_case" record;
  // null for the case folder as it is), with the settings.
  virtual void prepare(const std::filesystem::path& case_dir, const Json& alternative) = 0;
  // Meshes the working case; returns the cell count (SolverFailure mesh_failed when the mesh
  // cannot be made or is not sound).
  virtual size_t mesh() = 0;
  virtual MeshCells cells() = 0;
  // Runs the solver. A steady one hands each snapshot (every monitor_every iterations) with the
  // residuals of that iteration to `watch`, which returns true to ask the solver to stop.
  using Watch = std::function<bool(int iteration, const CellVelocity& velocity,
                                   const std::map<std::string, double>& residuals)>;
  virtual SolverRun solve(const Watch& watch) = 0;
  // After a solve, or on a finished case: the flow at every written time (`all_times`, a
  // transient solve) or at the last one.
  virtual std::vector<VelocityFrame> frames(bool all_times) = 0;
  virtual FlowRates flow_rates(const std::string& inlet, const std::string& outlet) = 0;
};

}  // namespace autogdm
