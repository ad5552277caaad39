// Filament engine figures on the GADEN comparison scenario: a 10 x 10 x 2.5 m domain at 0.1 m with
// one internal wall and an outlet, uniform 0.5 m/s wind, dt 0.1 s, 60 s, frames every 1 s, at
// 100 and 1000 filaments/s. Prints medians over repeats for 1 and 2 threads: filament-steps per
// second, render time per frame, and the whole run with dense frames written to gas.h5.
//
//   build/bin/bench-disperse [--repeats 3]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "autogdm/formats/field_file.hpp"
#include "filament_engine.hpp"

using namespace autogdm;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Figures {
  double total_s, step_s, render_s, write_s;
  uint64_t filament_steps;
  size_t frames;
};

Figures run_once(const FieldMetadata& wind_meta, const std::vector<float>& wind, double rate,
                 int threads, const std::filesystem::path& out) {
  FilamentParams p;
  p.threads = threads;
  p.seed = 7;
  FilamentEngine engine(wind_meta, p, {{{"point", {1.5, 5.0, 1.0}, {}}, rate}});
  engine.plan_substeps(0.5);
  FieldMetadata gas = wind_meta;
  gas.kind = FieldKind::kGas;
  gas.gas = "ethanol";
  gas.sources = {{"point", {1.5, 5.0, 1.0}, {}}};
  Figures f{0, 0, 0, 0, 0, 0};
  auto start = Clock::now();
  {
    FieldWriter writer(out, gas);
    for (int s = 1; s <= 600; ++s) {
      auto t0 = Clock::now();
      engine.step(wind);
      f.step_s += since(t0);
      if (s % 10 == 0) {
        t0 = Clock::now();
        std::vector<float> frame = engine.render();
        f.render_s += since(t0);
        t0 = Clock::now();
        writer.append_frame(s * 0.1, frame);
        f.write_s += since(t0);
        ++f.frames;
      }
    }
    writer.finish();
  }
  f.total_s = since(start);
  f.filament_steps = engine.counts().filament_steps;
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 3;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
  }
  FieldMetadata meta;
  meta.kind = FieldKind::kWind;
  meta.grid = {0.1, {0, 0, 0}, 100, 100, 25};
  meta.occupancy.assign(meta.grid.cells(), kCellFree);
  for (int k = 0; k < 25; ++k)
    for (int j = 0; j < 100; ++j)
      for (int i = 0; i < 100; ++i) {
        if (i == 50 && j < 60)
          meta.occupancy[meta.grid.index(i, j, k)] = kCellSolid;  // internal wall
        if (i == 99 && j >= 40 && j < 60) meta.occupancy[meta.grid.index(i, j, k)] = kCellOutlet;
      }
  std::vector<float> wind(meta.frame_values(), 0.0f);
  for (size_t c = 0; c < meta.grid.cells(); ++c) {
    if (meta.occupancy[c] != kCellSolid) wind[3 * c] = 0.5f;
  }
  std::filesystem::path out = std::filesystem::temp_directory_path() /
                              ("bench-disperse-" + std::to_string(getpid()) + ".h5");
  std::printf(
      "scenario: 10 x 10 x 2.5 m at 0.1 m (250k cells), internal wall, outlet, uniform 0.5 m/s, dt "
      "0.1 s, "
      "60 s, frames every 1 s; medians of %d runs\n",
      repeats);
  std::printf(
      "GADEN 3.0 anchor on this machine kind (issue 5): 0.34 s / 2.2 s without saving, 0.47 s / "
      "3.5 s "
      "saving filament lists, no concentration grids\n");
  for (double rate : {100.0, 1000.0}) {
    for (int threads : {1, 2}) {
      std::vector<double> total, steps, render, write, rate_steps;
      uint64_t filament_steps = 0;
      size_t frames = 0;
      for (int r = 0; r < repeats; ++r) {
        Figures f = run_once(meta, wind, rate, threads, out);
        total.push_back(f.total_s);
        steps.push_back(f.step_s);
        render.push_back(f.render_s / double(f.frames));
        write.push_back(f.write_s / double(f.frames));
        filament_steps = f.filament_steps;
        frames = f.frames;
      }
      std::printf(
          "%5.0f filaments/s, %d thread%s: whole run with dense frames into gas.h5 %.3f s; motion "
          "%.3f s "
          "(%.1f M filament-steps/s, %.3f us each); render %.2f ms/frame; write %.2f ms/frame; %zu "
          "frames\n",
          rate, threads, threads > 1 ? "s" : " ", median(total), median(steps),
          double(filament_steps) / median(steps) / 1e6,
          median(steps) / double(filament_steps) * 1e6, median(render) * 1e3, median(write) * 1e3,
          frames);
    }
  }
  std::filesystem::remove(out);
  std::filesystem::path xdmf = out;
  std::filesystem::remove(xdmf.replace_extension(".xdmf"));
  return 0;
}
