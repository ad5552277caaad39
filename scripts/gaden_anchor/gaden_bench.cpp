// GADEN 3.0 (MAPIRlab/gaden_core) on bench-disperse's scenario, for side-by-side timings: a
// 10 x 10 x 2.5 m domain at 0.1 m, a wall at x 5.0-5.1 m for y < 6 m, an outlet at x > 9.9 m for
// 4 <= y < 6 m, uniform 0.5 m/s along x, a point source at (1.5, 5, 1) m releasing ethanol
// filaments (100 ppm at the centre), dt 0.1 s, 600 steps. Prints the seconds of the 600 steps and
// the filaments alive. Not part of the build: scripts/gaden_anchor/compare.sh builds it against a
// GADEN checkout (it needs GADEN's sources, which this repository does not carry).
//
//   gaden-bench RATE SAVE DIR   (SAVE 1: GADEN writes its filament lists to DIR every 1 s)
#include <gaden/RunningSimulation.hpp>
#include <gaden/datatypes/sources/PointSource.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
using namespace gaden;
int main(int argc, char** argv) {
  float rate = std::atof(argv[1]);
  bool save = std::atoi(argv[2]);
  EnvironmentConfiguration cfg;
  auto& d = cfg.environment.description;
  d.dimensions = {100, 100, 25};
  d.minCoord = {0, 0, 0};
  d.maxCoord = {10, 10, 2.5};
  d.cellSize = 0.1f;
  size_t n = 100 * 100 * 25;
  cfg.environment.cells.assign(n, Environment::CellState::Free);
  std::vector<Vector3> wind(n, Vector3{0.5f, 0, 0});
  for (int k = 0; k < 25; ++k)
    for (int j = 0; j < 100; ++j)
      for (int i = 0; i < 100; ++i) {
        size_t c = i + j * 100 + size_t(k) * 10000;
        if (i == 50 && j < 60) { cfg.environment.cells[c] = Environment::CellState::Obstacle; wind[c] = {0, 0, 0}; }
        if (i == 99 && j >= 40 && j < 60) cfg.environment.cells[c] = Environment::CellState::Outlet;
      }
  cfg.windSequence.Initialize(std::vector<std::vector<Vector3>>{wind}, n, {});
  RunningSimulation::Parameters p;
  auto src = std::make_shared<PointSource>();
  src->sourcePosition = {1.5f, 5.0f, 1.0f};
  src->gasType = GasType::ethanol;
  p.source = src;
  p.deltaTime = 0.1f;
  p.numFilaments_sec = rate;
  p.filamentPPMcenter_initial = 100;
  p.expectedNumIterations = 600;
  p.saveResults = save;
  p.saveDeltaTime = 0.99f;
  p.saveDataDirectory = argv[3];
  auto t0 = std::chrono::steady_clock::now();
  RunningSimulation sim(p, cfg);
  for (int s = 0; s < 600; ++s) sim.AdvanceTimestep();
  double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%.4f %zu\n", t, sim.GetFilaments().size());
}
