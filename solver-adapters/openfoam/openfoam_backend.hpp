#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "openfoam_case.hpp"
#include "solver_backend.hpp"

namespace autogdm {

// Initial residuals per iteration from a simpleFoam log ("Time = N" blocks, the first
// "Solving for X, Initial residual = R" of each field in the block). Incremental: feed the whole
// growing log each time; only new, complete blocks are parsed (`finished`: the solver has
// exited, its last block is complete too).
class ResidualLog {
 public:
  void update(const std::string& log_text, bool finished = false);
  // Residuals of iteration n; empty when that block is not complete yet.
  std::map<std::string, double> at(int iteration) const;
  // True once the block after `iteration` has reached its pressure solve: every rank has then
  // finished writing `iteration`'s fields.
  bool past(int iteration) const { return complete_ > iteration; }
  int last_complete() const { return complete_; }

 private:
  size_t parsed_ = 0;
  int complete_ = 0;
  std::map<int, std::map<std::string, double>> residuals_;
};

// GLIBC_TUNABLES for the OpenFOAM steps: glibc's malloc keeps freed memory instead of handing it
// back to the kernel and faulting it in again. OpenFOAM allocates and frees field-sized
// temporaries (8 MB tensors at 110k cells) many times per iteration; with glibc's defaults the
// top of the heap is trimmed after each, and the page faults took a third of simpleFoam's time
// (measured on a 113k-cell case, 30 iterations, one process: 8.7 s against 5.4 s; residuals
// identical). `existing` (the caller's GLIBC_TUNABLES, may be null) goes last, so a setting the
// user made wins.
std::string openfoam_malloc_tunables(const char* existing);

// The OpenFOAM v1912 back-end: blockMesh, surfaceFeatureExtract, snappyHexMesh and checkMesh;
// postProcess for the cell geometry and the flow rates; potentialFoam, decomposePar, simpleFoam or
// pimpleFoam (mpirun when processors > 1) and reconstructPar. Each step's log goes to
// LOGS/STEP.log. `note` gets a line per step ("blockMesh: 1.2 s").
// FoamCaseSpec's case description (to_json) is what the case stage records for another
// boundary pair; `environment` resolves its STL.
std::unique_ptr<SolverBackend> make_openfoam_backend(const std::filesystem::path& work,
                                                     const std::filesystem::path& logs,
                                                     const std::filesystem::path& environment,
                                                     const SolverSettings& settings,
                                                     std::function<void(const std::string&)> note);

}  // namespace autogdm
