// autogdm render FILE_OR_DIR --out PICS: pictures of gas and wind files.
#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/version.hpp"
#include "field_render.hpp"

int main(int argc, char** argv) {
  using namespace autogdm;
  namespace fs = std::filesystem;
  CLI::App app(
      "autogdm render: PNG heat maps of a z-slice (walls, outlets and sources drawn), the time "
      "average, wind speed with arrows, a contact sheet and optionally an MJPG video",
      "autogdm render");
  app.set_version_flag("--version", std::string("autogdm ") + kAutogdmVersion);
  std::string input, times;
  RenderOptions o;
  std::string out;
  app.add_option("input", input, "gas.h5, wind.h5, or an environment folder holding them")
      ->required();
  app.add_option("--out", out, "folder for the pictures")->required();
  app.add_option("--z", o.z,
                 "slice height in metres (default: the source height, else mid-height)");
  app.add_option("--times", times,
                 "comma-separated times in seconds (default: six spread over the run)");
  app.add_option("--scale", o.scale, "pixels per cell (default: about 600 px across)");
  app.add_option("--max", o.max_value,
                 "top of the colour scale (default: the largest value shown)");
  app.add_flag("--log", o.log_scale, "logarithmic colour scale");
  app.add_flag("--video", o.video, "also write an MJPG AVI of every frame");
  app.add_option("--fps", o.fps, "video frames per second")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    o.out = out;
    if (!times.empty()) {
      std::stringstream parts(times);
      std::string item;
      while (std::getline(parts, item, ',')) o.times.push_back(parse_double(item, "--times"));
    }
    std::vector<fs::path> files;
    if (fs::is_directory(input)) {
      for (const char* name : {"gas.h5", "wind.h5"}) {
        if (fs::exists(fs::path(input) / name)) files.push_back(fs::path(input) / name);
      }
      if (files.empty()) throw Error(input + ": holds neither gas.h5 nor wind.h5");
    } else {
      files.push_back(input);
    }
    for (const fs::path& path : files) {
      FieldFile file(path);
      for (const fs::path& written : render_field(file, o)) std::cout << written.string() << '\n';
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "autogdm-render: error: " << e.what() << '\n';
    return 1;
  }
}
