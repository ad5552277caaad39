// autogdm inspect FILE [--probe x,y,z,t]: what a gas or wind file holds, and whether it is intact.
#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_sampler.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/version.hpp"
#include "field_summary.hpp"

int main(int argc, char** argv) {
  using namespace autogdm;
  CLI::App app(
      "autogdm inspect: format version, grid, times, value ranges, sources, compression and "
      "checksum status of a gas.h5 or wind.h5 file",
      "autogdm inspect");
  app.set_version_flag("--version", std::string("autogdm ") + kAutogdmVersion);
  std::string path, probe, time_mode = "hold";
  app.add_option("file", path, "gas.h5 or wind.h5")->required();
  app.add_option("--probe", probe, "print the value at x,y,z,t (metres, seconds)");
  bool full_provenance = false;
  app.add_flag("--provenance", full_provenance, "print the whole provenance record (JSON)");
  app.add_option("--time", time_mode, "time interpolation for --probe: hold or linear")
      ->check(CLI::IsMember({"hold", "linear"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    auto file = std::make_shared<FieldFile>(path);
    if (!probe.empty()) {
      std::vector<double> p;
      std::stringstream parts(probe);
      std::string item;
      while (std::getline(parts, item, ',')) p.push_back(parse_double(item, "--probe"));
      if (p.size() != 4) throw Error("--probe needs x,y,z,t, got '" + probe + "'");
      FieldSampler sampler(file);
      TimeMode mode = time_mode == "linear" ? TimeMode::kLinear : TimeMode::kHold;
      if (file->meta().kind == FieldKind::kWind) {
        auto w = sampler.wind(p[0], p[1], p[2], p[3], mode);
        std::cout << format_significant(w[0], 6) << " " << format_significant(w[1], 6) << " "
                  << format_significant(w[2], 6) << " m/s\n";
      } else {
        std::cout << format_significant(sampler.value(p[0], p[1], p[2], p[3], mode), 6) << " ppm\n";
      }
      return 0;
    }
    FieldSummary summary = summarise_field(*file);
    std::cout << describe_field(*file, summary, full_provenance);
    return summary.damaged.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "autogdm-inspect: error: " << e.what() << '\n';
    return 1;
  }
}
