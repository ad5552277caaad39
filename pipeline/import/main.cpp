// autogdm import swarmulator SRC --out ENV: an environment folder from an AutoGDM / Swarmulator
// environment (the Sniffy Bug paper's simulator input), so autogdm bench runs on its walls and gas.
#include <CLI/CLI.hpp>
#include <iostream>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/version.hpp"
#include "swarmulator_import.hpp"

int main(int argc, char** argv) {
  using namespace autogdm;
  CLI::App app("autogdm import: environment folders from other tools' formats", "autogdm import");
  app.set_version_flag("--version", std::string("autogdm ") + kAutogdmVersion);
  app.require_subcommand(1);
  CLI::App* sw = app.add_subcommand(
      "swarmulator",
      "an AutoGDM/Swarmulator environment (walls.txt, gas_data.bin and/or gas_simulations/, "
      "spawn_pnts.txt, headings.txt) as occupancy.png, line_walls.csv, spawns.json, gas.h5 and "
      "wind.h5 (when the frames carry wind)");
  std::string source, out;
  bool force = false;
  sw->add_option("source", source, "the Swarmulator environment folder")->required();
  sw->add_option("--out", out, "the environment folder to write")->required();
  sw->add_flag("--force", force, "replace an existing --out folder");
  std::string gas_grid = "data";
  sw->add_option("--gas-grid", gas_grid,
                 "data: the gas data's own square cells from the walls' lower-left corner (the "
                 "default); swarmulator: the simulator code's lookup, which stretches the grid "
                 "over the walls' box (docs/benchmark.md)")
      ->check(CLI::IsMember({"data", "swarmulator"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    ImportReport r = import_swarmulator(source, out, force, gas_grid);
    std::cerr << "import: " << out << ": " << r.nx << " x " << r.ny << " cells of "
              << format_number(r.cell) << " m (" << r.solid_cells << " solid"
              << (r.walls_short_m > 1e-9 ? ", the walls " + format_significant(r.walls_short_m, 3) +
                                               " m short of the gas grid, --gas-grid " + r.gas_grid
                                         : std::string())
              << "), " << r.wall_segments << " wall segments, " << r.frames << " gas frames from "
              << r.gas_from << ", " << (r.wind ? "wind.h5 written" : "no wind data") << ", "
              << r.spawns << " spawns\n";
    return 0;
  } catch (const Error& e) {
    std::cerr << "autogdm import: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "autogdm import: " << e.what() << '\n';
    return 1;
  }
}
