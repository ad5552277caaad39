#include "run_command.hpp"

#include <CLI/CLI.hpp>
#include <iostream>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/json_file.hpp"
#include "autogdm/pipeline/stage.hpp"
#include "autogdm/pipeline/version.hpp"
#include "stage_registry.hpp"

namespace autogdm {
namespace fs = std::filesystem;

int run_command(int argc, char** argv) {
  CLI::App app(
      "autogdm run: run every pipeline stage on an environment folder, in order, skipping each "
      "stage whose outputs are complete and match its inputs and options",
      "autogdm run");
  std::string dir, config;
  bool force = false;
  app.add_option("dir", dir, "environment folder (created by the first stage if missing)")
      ->required();
  app.add_option("--config", config,
                 "YAML config with a section per stage (envgen:, stl:, ...) holding its options")
      ->check(CLI::ExistingFile);
  app.add_flag("--force", force, "rerun every stage even when up to date");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  try {
    // Outputs without a record are someone's data (an imported plan, a copied gas.h5), not a
    // half-built environment: regenerating over them would destroy them.
    fs::path env_file = fs::path(dir) / kEnvFileName;
    bool recorded = false;
    if (fs::exists(env_file)) {
      Json env = read_json_file(env_file);
      recorded = (env.contains("stages") && !env["stages"].empty()) || env.contains("import");
    }
    if (!recorded) {
      for (const char* file : {"occupancy.png", "flow_volume.stl", "wind.h5", "gas.h5"}) {
        if (!fs::exists(fs::path(dir) / file)) continue;
        throw Error(
            (fs::path(dir) / kEnvFileName).string() + " is missing or holds no stage record, " +
            "yet " + (fs::path(dir) / file).string() +
            " is there: not an autogdm environment. Run autogdm envgen (or autogdm import) " +
            "on it, or give an empty folder");
      }
    }
    const auto& stages = pipeline_stages();
    // Every stage's section of the config is checked before the first stage runs: a typo under
    // disperse: stops the run now, not after the CFD.
    if (!config.empty()) {
      for (const Stage* stage : stages) {
        OptionSet options(stage->name);
        stage->declare(options);
        options.apply_config_file(config);
      }
    }
    auto stage_options = [&](const Stage& stage) {
      OptionSet options(stage.name);
      stage.declare(options);
      options.set(stage.dir_option, dir, OptionSource::kCommandLine);
      if (fs::exists(fs::path(dir) / kEnvFileName)) {
        Json record = stage_record(dir, stage.name);
        if (!record.is_null()) options.apply_record(record);
      }
      if (!config.empty()) options.apply_config_file(config);
      stage.resolve(options);
      return options;
    };
    // And every stage's options are resolved together up front: a value a later stage cannot
    // take (an inlet speed that makes k zero, a path OpenFOAM refuses) stops the run before the
    // first stage writes anything.
    for (const Stage* stage : stages) {
      try {
        stage_options(*stage);
      } catch (const Error& e) {
        throw Error("stage " + stage->name + ": " + e.what());
      }
    }
    fs::create_directories(dir);
    FolderLock lock(dir);  // for the whole run, not stage by stage
    for (size_t k = 0; k < stages.size(); ++k) {
      const Stage& stage = *stages[k];
      std::string label =
          "[" + std::to_string(k + 1) + "/" + std::to_string(stages.size()) + "] " + stage.name;
      OptionSet options = stage_options(stage);
      // A stage whose input no earlier stage here writes (wind.h5 until the solve stage lands)
      // ends the run, saying what to bring.
      for (const fs::path& input : stage.inputs(options)) {
        if (input.is_relative() && !fs::exists(fs::path(dir) / input)) {
          std::cerr << "autogdm run: " << label << ": stopped: it needs "
                    << (fs::path(dir) / input).string()
                    << ", which no stage before it writes yet; put one there (docs/format.md) and "
                       "run again\n";
          return 0;
        }
      }
      std::string why;
      if (!force && stage_up_to_date(stage, options, &why)) {
        std::cerr << "autogdm run: " << label << ": up to date, skipped\n";
        continue;
      }
      std::cerr << "autogdm run: " << label << ": running (" << why << ")\n";
      Log log(stage.name);
      try {
        run_stage(stage, options, log);
      } catch (const Error& e) {
        throw Error("stage " + stage.name + " failed: " + e.what());
      }
    }
    std::cerr << "autogdm run: " << dir << " is complete\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "autogdm run: error: " << e.what() << '\n';
    if (hdf5_writer_left_open()) exit_without_hdf5_shutdown(1);
    return 1;
  }
}

}  // namespace autogdm
