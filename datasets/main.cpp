// autogdm dataset: build, resume, verify and publish environment sets (docs/dataset.md).
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <thread>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "autogdm/pipeline/version.hpp"
#include "executors.hpp"
#include "stage_registry.hpp"

namespace {

using namespace autogdm;

std::string command_line(int argc, char** argv) {
  std::string s = "autogdm dataset";
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    s += " " + (a.find_first_of(" \"'") == std::string::npos ? a : "'" + a + "'");
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("autogdm dataset: build, resume, verify and publish environment sets",
               "autogdm dataset");
  app.set_version_flag("--version", std::string("autogdm ") + kAutogdmVersion);
  app.require_subcommand(1);

  DatasetPlan plan;
  std::string out, config, executor = "local", preset;
  int jobs = 1;
  long long seed = 1;
  SlurmOptions slurm;
  bool quiet = false;
  CLI::App* build =
      app.add_subcommand("build", "build (or resume) a dataset: every stage of every environment");
  build->add_option("--out", out, "dataset folder")->required();
  build->add_option("--count", plan.count, "environments")->required()->check(CLI::PositiveNumber);
  build->add_option("--seed", seed, "dataset seed; environment k's seeds derive from it and k")
      ->capture_default_str();
  build->add_option("--preset", preset, "envgen preset (classic, cluttered, office)");
  build->add_option("--config", config, "YAML config, a section per stage (as autogdm run)")
      ->check(CLI::ExistingFile);
  build
      ->add_option("--jobs", jobs,
                   "environments at once (local); each solve runs the recipe's CFD processes "
                   "(solve np in --config, 2 by default) whatever this is")
      ->capture_default_str();
  build->add_option("--retries", plan.retries, "fresh boundary choices after a CFD failure")
      ->capture_default_str();
  build->add_flag("--require-converged", plan.require_converged,
                  "an unsteady or capped flow counts as a CFD failure: retried with another "
                  "boundary pair, failed after --retries");
  build->add_option("--executor", executor, "local or slurm")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->capture_default_str();
  build->add_option("--slurm-cpus", slurm.cpus, "slurm: CPUs per task (not the solve's --np)")
      ->capture_default_str();
  build->add_option("--slurm-mem", slurm.memory, "slurm: memory per task")->capture_default_str();
  build->add_option("--slurm-time", slurm.time, "slurm: time limit per task")
      ->capture_default_str();
  build->add_option("--slurm-partition", slurm.partition, "slurm: partition");
  build->add_flag("--wait", slurm.wait, "slurm: wait for the collect job and report");
  build->add_flag("--quiet", quiet, "no progress on stderr");

  std::string dir;
  int index = -1;
  CLI::App* one =
      app.add_subcommand("build-one", "build one environment of a prepared dataset (a Slurm task)");
  one->add_option("dir", dir, "dataset folder")->required();
  one->add_option("--index", index, "environment index")->required();
  CLI::App* collect = app.add_subcommand(
      "collect", "write manifest.json and the card from the environments' status");
  collect->add_option("dir", dir, "dataset folder")->required();
  CLI::App* verify =
      app.add_subcommand("verify", "check checksums, formats and completeness; name each bad file");
  verify->add_option("dir", dir, "dataset folder")->required();
  std::string archive_dir;
  CLI::App* publish =
      app.add_subcommand("publish", "a tar + zstd archive with checksums and the card");
  publish->add_option("dir", dir, "dataset folder")->required();
  publish->add_option("--out", archive_dir, "folder for the archive")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*build) {
      plan.dir = out;
      plan.seed = uint64_t(seed);
      plan.preset = preset;
      if (!config.empty()) {
        // A typo stops the build here, naming file and line, not in every environment's run.
        for (const Stage* stage : pipeline_stages()) {
          OptionSet options(stage->name);
          stage->declare(options);
          options.apply_config_file(config);
        }
      }
      plan.config = config.empty() ? Json::object() : yaml_file_to_json(config);
      plan.command = command_line(argc, argv);
      // The CFD process count is part of the recipe (it changes the wind in its last digits,
      // and so the gas): the config's `solve: np`, else 2, whatever --jobs or --slurm-cpus say
      // (they decide only how many environments run at once and what each task may use).
      plan.solver_cores = kDefaultSolverProcesses;
      if (plan.config.contains("solve") && plan.config["solve"].contains("np")) {
        const Json& np = plan.config["solve"]["np"];
        try {
          plan.solver_cores = np.is_number() ? np.get<int>() : std::stoi(np.get<std::string>());
        } catch (const std::exception&) {
          throw Error(config + ": solve np must be a whole number, not " + np.dump());
        }
        if (plan.solver_cores < 1 || plan.solver_cores > 1024)
          throw Error(config + ": solve np must be 1 to 1024, not " + np.dump());
      }
      if (executor == "slurm" && slurm.cpus < plan.solver_cores)
        std::cerr << "dataset: --slurm-cpus " << slurm.cpus << " is fewer than the recipe's "
                  << plan.solver_cores << " CFD processes (solve np): each solve will share them\n";
      if (plan.retries < 0) throw Error("--retries cannot be negative");
      plan = prepare_dataset(plan);
      int failed = executor == "slurm" ? (slurm.jobs = jobs, build_slurm(plan, slurm))
                                       : build_local(plan, jobs, quiet);
      return failed ? 3 : 0;
    }
    if (*one) {
      DatasetPlan p = read_plan(dir);
      if (index < 0 || index >= p.count)
        throw Error("--index " + std::to_string(index) + " is outside 0 .. " +
                    std::to_string(p.count - 1));
      Json status = build_environment(p, index);
      std::cerr << "dataset: " << status["name"].get<std::string>() << ": "
                << status["status"].get<std::string>()
                << (status.contains("failure") ? " (" + status["failure"].get<std::string>() + ")"
                                               : "")
                << '\n';
      return status["status"] == "done" ? 0 : 3;
    }
    if (*collect) {
      Json m = collect_dataset(dir);
      std::cerr << "dataset: " << m["done"].get<int>() << "/" << m["count"].get<int>() << " done, "
                << m["failed"].get<int>() << " failed\n";
      return 0;
    }
    if (*verify) {
      std::vector<std::string> problems = verify_dataset(dir);
      for (const std::string& p : problems) std::cout << "BAD " << p << '\n';
      if (!problems.empty()) {
        std::cerr << "autogdm dataset verify: " << problems.size() << " problems in " << dir
                  << '\n';
        return 1;
      }
      std::cout << dir << ": verified (checksums, formats, completeness)\n";
      return 0;
    }
    if (*publish) {
      std::cout << publish_dataset(dir, archive_dir).string() << '\n';
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "autogdm dataset: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
