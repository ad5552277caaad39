#pragma once

#include "dataset.hpp"

namespace autogdm {

// Builds every environment not yet done, J at a time on this machine, with progress on stderr,
// then collects the manifest and card. Returns the number of failed environments.
int build_local(const DatasetPlan& plan, int jobs, bool quiet);

struct SlurmOptions {
  int jobs = 4;  // array tasks running at once
  int cpus = 1;  // per task
  std::string memory = "4G", time = "01:00:00", partition;
  bool wait = false;  // block until the collect job has finished
};

// Writes D/slurm/build.sbatch (a job array, one task per environment, each running
// `autogdm dataset build-one`) and D/slurm/collect.sbatch (after the array, whatever its tasks'
// outcome), submits both with sbatch and prints how to follow them. With wait, returns when the
// collect job is done and reports like build_local.
int build_slurm(const DatasetPlan& plan, const SlurmOptions& options);

}  // namespace autogdm
