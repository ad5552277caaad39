#include "sim/synthetic_environment.hpp"

#include <cmath>

#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/sha256.hpp"

namespace autogdm {

void write_synthetic_environment(const std::filesystem::path& dir, const SyntheticEnvironment& s) {
  std::filesystem::create_directories(dir);
  FieldMetadata meta;
  meta.grid.cell = 0.1;
  meta.grid.nx = int(std::lround(s.width / 0.1));
  meta.grid.ny = int(std::lround(s.height / 0.1));
  meta.grid.nz = 10;
  const Grid3& g = meta.grid;
  meta.occupancy.assign(g.cells(), kCellFree);
  int wall_i = g.nx / 2, door_lo = g.ny / 2 + 5, door_hi = door_lo + 12;
  for (int k = 0; k < g.nz; ++k) {
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        bool border = i == 0 || j == 0 || i == g.nx - 1 || j == g.ny - 1;
        bool wall = s.wall && i == wall_i && (j < door_lo || j >= door_hi);
        if (border || wall) meta.occupancy[g.index(i, j, k)] = kCellSolid;
      }
    }
  }
  for (int k = 0; k < g.nz; ++k)
    for (int j = 1; j < g.ny - 1; ++j) meta.occupancy[g.index(g.nx - 1, j, k)] = kCellOutlet;
  double sx = 1.5, sy = s.height / 2, sz = 0.5;

  FieldMetadata wind_meta = meta;
  wind_meta.kind = FieldKind::kWind;
  FieldWriter wind(dir / "wind.h5", wind_meta);
  std::vector<float> w(g.cells() * 3, 0.0f);
  for (size_t c = 0; c < g.cells(); ++c)
    if (meta.occupancy[c] != kCellSolid) w[c * 3] = float(s.wind_speed);
  wind.append_frame(0, w);
  wind.finish();

  meta.kind = FieldKind::kGas;
  meta.gas = "ethanol";
  meta.sources = {GasSource{"point", {sx, sy, sz}, {0, 0, 0}}};
  meta.release = {{"synthetic", "steady Gaussian plume"}};
  FieldWriter gas(dir / "gas.h5", meta);
  std::vector<float> c(g.cells(), 0.0f);
  for (int f = 0; f < s.frames; ++f) {
    // A slow meander so frames differ: the plume's axis swings by 0.3 m.
    double axis = sy + 0.3 * std::sin(0.3 * f);
    for (int k = 0; k < g.nz; ++k) {
      for (int j = 0; j < g.ny; ++j) {
        for (int i = 0; i < g.nx; ++i) {
          size_t n = g.index(i, j, k);
          double x = (i + 0.5) * g.cell, y = (j + 0.5) * g.cell, z = (k + 0.5) * g.cell;
          double down = x - sx;
          double value = 0;
          if (meta.occupancy[n] != kCellSolid) {
            double sigma = 0.15 + 0.12 * std::max(0.0, down);
            double r2 = (y - axis) * (y - axis) + (z - sz) * (z - sz);
            if (down < 0) r2 += down * down * 16;  // little upwind
            value = s.peak_ppm * 0.15 / sigma * std::exp(-r2 / (2 * sigma * sigma));
          }
          c[n] = float(value);
        }
      }
    }
    gas.append_frame(f, c);
  }
  gas.finish();
  // Recorded like an import, so that disperse takes this known wind as vouched for.
  Json outputs = Json::object();
  for (const char* name : {"wind.h5", "gas.h5"}) outputs[name] = sha256_file_hex(dir / name);
  write_json_file(dir / "env.json",
                  {{"import", {{"format", "autogdm-synthetic"}, {"outputs", outputs}}}});
}

}  // namespace autogdm
