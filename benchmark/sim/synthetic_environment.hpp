#pragma once

#include <filesystem>

namespace autogdm {

// A small environment folder for tests and benchmarks, written without CFD: a width x height
// room of 0.1 m cells, 1 m high, with a wall across x = width / 2 that has a 1.2 m door, a uniform
// +x wind (wind.h5) and a steady Gaussian plume from a point source at (1.5, height / 2, 0.5)
// spreading downwind (gas.h5, `frames` one-second frames). Not a physical dispersion result: a
// known field to test the simulator against.
struct SyntheticEnvironment {
  double width = 10, height = 10;
  int frames = 11;
  double wind_speed = 0.5;
  double peak_ppm = 100;
  bool wall = true;
};

void write_synthetic_environment(const std::filesystem::path& dir, const SyntheticEnvironment& s);

}  // namespace autogdm
