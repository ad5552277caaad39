// Filament engine figures on the GADEN comparison scenario: a 10 x 10 x 2.5 m domain (0.1 m cells
// unless --cell) with one internal wall (x 5.0-5.1 m, y < 6 m) and an outlet (x > 9.9 m, 4 <= y <
// 6 m), uniform 0.5 m/s along x, a point source at (1.5, 5, 1) m, dt 0.1 s, 60 s, a dense frame
// every 1 s written to gas.h5 as the disperse stage does (61 frames, t = 0 included). Prints, for
// each rate and thread count, the median and minimum over the repeats of the whole run, and the
// medians of motion, rendering and the time the run waited for the writer, and what rendering has
// to do whatever its method: the cells of every filament's cutoff box (cutoff_sigmas sigma each
// way, clipped to the grid), summed over the filaments, and the non-zero cells of the frame that
// results (counted in one more, untimed run of each case). As in the stage, frames
// are compressed on a writer thread of their own when more than one thread is asked for; one
// thread writes them itself (so "1 thread" is one thread in all) unless --writer-thread. Runs are
// interleaved (repeat r of every case before repeat r + 1), so a slow spell of a shared machine
// hits every case alike.
//
//   build/bin/bench-disperse [--repeats 5] [--cell 0.1] [--rates 100,1000] [--threads 1,2]
//                            [--writer-thread] [--zstd-level 3] [--gaden-times FILE]
//
// FILE: CSV lines `rate,threads,seconds` (a header line is skipped), e.g. GADEN's times measured on
// the same machine; the table then shows our median over theirs.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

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
  size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

struct Figures {
  double total_s = 0, step_s = 0, render_s = 0, write_s = 0;
  double box_cells = 0, nonzero_cells = 0;  // summed over the frames
  uint64_t filament_steps = 0;
  size_t frames = 0;
};

Figures run_once(const FieldMetadata& wind_meta, const std::vector<float>& wind, double rate,
                 int threads, bool writer_thread, int zstd_level, const std::filesystem::path& out,
                 bool count = false) {
  FilamentParams p;
  p.threads = threads;
  p.seed = 7;
  FilamentEngine engine(wind_meta, p, {{{"point", {1.5, 5.0, 1.0}, {}}, rate}});
  engine.plan_substeps(0.5);
  FieldMetadata gas = wind_meta;
  gas.kind = FieldKind::kGas;
  gas.gas = "ethanol";
  gas.sources = {{"point", {1.5, 5.0, 1.0}, {}}};
  Figures f;
  auto start = Clock::now();
  {
    QueuedFieldWriter writer(out, gas, zstd_level, writer_thread);
    auto frame_out = [&](int s) {
      auto t0 = Clock::now();
      std::vector<float> frame = writer.spare_buffer();
      engine.render(frame);
      f.render_s += since(t0);
      if (count) {
        const Grid3& g = wind_meta.grid;
        auto cells = [&](double at, double reach, double origin, int n) {
          int lo = std::max(0, int(std::floor((at - reach - origin) / g.cell)));
          int hi = std::min(n - 1, int(std::floor((at + reach - origin) / g.cell)));
          return double(std::max(0, hi - lo + 1));
        };
        for (const Filament& m : engine.filaments()) {
          double reach = p.cutoff_sigmas * engine.sigma_m(m);
          f.box_cells += cells(m.x, reach, g.origin[0], g.nx) *
                         cells(m.y, reach, g.origin[1], g.ny) *
                         cells(m.z, reach, g.origin[2], g.nz);
        }
        for (float v : frame) f.nonzero_cells += v != 0;
      }
      t0 = Clock::now();
      writer.append_frame(s * 0.1, std::move(frame));
      f.write_s += since(t0);
      ++f.frames;
    };
    frame_out(0);
    for (int s = 1; s <= 600; ++s) {
      auto t0 = Clock::now();
      engine.step(wind);
      f.step_s += since(t0);
      if (s % 10 == 0) frame_out(s);
    }
    auto t0 = Clock::now();
    writer.finish();
    f.write_s += since(t0);
  }
  f.total_s = since(start);
  f.filament_steps = engine.counts().filament_steps;
  return f;
}

std::vector<double> number_list(const char* text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::stod(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  double cell = 0.1;
  std::vector<double> rates{100, 1000}, thread_counts{1, 2};
  std::map<std::pair<int, int>, double> gaden;
  std::string gaden_file;
  bool writer_thread = false;
  int level = 3;  // the disperse stage's default --zstd-level
  for (int i = 1; i < argc; ++i) {
    bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--repeats") && has_value) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--cell") && has_value) {
      cell = std::atof(argv[++i]);
    } else if (!std::strcmp(argv[i], "--rates") && has_value) {
      rates = number_list(argv[++i]);
    } else if (!std::strcmp(argv[i], "--threads") && has_value) {
      thread_counts = number_list(argv[++i]);
    } else if (!std::strcmp(argv[i], "--zstd-level") && has_value) {
      level = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--writer-thread")) {
      writer_thread = true;
    } else if (!std::strcmp(argv[i], "--gaden-times") && has_value) {
      gaden_file = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: bench-disperse [--repeats N] [--cell M] [--rates R,R] [--threads T,T] "
                   "[--writer-thread] [--zstd-level L] [--gaden-times FILE]\n(unknown or "
                   "incomplete option '%s')\n",
                   argv[i]);
      return 2;
    }
  }
  if (!(cell >= 0.02 && cell <= 0.5)) {
    std::fprintf(stderr, "bench-disperse: --cell %g is outside 0.02-0.5 m\n", cell);
    return 2;
  }
  if (!gaden_file.empty()) {
    std::ifstream in(gaden_file);
    if (!in) {
      std::fprintf(stderr, "bench-disperse: cannot read --gaden-times %s\n", gaden_file.c_str());
      return 2;
    }
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      double rate, threads, seconds;
      if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &rate, &threads, &seconds) == 3) {
        gaden[{int(rate), int(threads)}] = seconds;
      } else if (number > 1 && !line.empty()) {
        std::fprintf(stderr, "bench-disperse: %s line %d is not 'rate,threads,seconds': %s\n",
                     gaden_file.c_str(), number, line.c_str());
        return 2;
      }
    }
  }

  FieldMetadata meta;
  meta.kind = FieldKind::kWind;
  int nx = int(std::lround(10 / cell)), nz = int(std::lround(2.5 / cell));
  meta.grid = {cell, {0, 0, 0}, nx, nx, nz};
  meta.occupancy.assign(meta.grid.cells(), kCellFree);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < nx; ++j)
      for (int i = 0; i < nx; ++i) {
        double x = (i + 0.5) * cell, y = (j + 0.5) * cell;
        if (x > 5.0 && x < 5.1 && y < 6.0) meta.occupancy[meta.grid.index(i, j, k)] = kCellSolid;
        if (x > 9.9 && y >= 4.0 && y < 6.0) meta.occupancy[meta.grid.index(i, j, k)] = kCellOutlet;
      }
  std::vector<float> wind(meta.frame_values(), 0.0f);
  for (size_t c = 0; c < meta.grid.cells(); ++c) {
    if (meta.occupancy[c] != kCellSolid) wind[3 * c] = 0.5f;
  }
  std::filesystem::path out = std::filesystem::temp_directory_path() /
                              ("bench-disperse-" + std::to_string(getpid()) + ".h5");
  std::printf(
      "scenario: 10 x 10 x 2.5 m at %g m (%d x %d x %d cells), internal wall, outlet, uniform "
      "0.5 m/s, dt 0.1 s, 60 s, 61 dense frames into gas.h5; %d interleaved repeats\n",
      cell, nx, nx, nz, repeats);

  struct Case {
    double rate;
    int threads;
    std::vector<double> total, steps, render, write;
    uint64_t filament_steps = 0;
    double box_cells = 0, nonzero_cells = 0;  // per frame (the same in every repeat)
  };
  std::vector<Case> cases;
  for (double rate : rates)
    for (double threads : thread_counts) cases.push_back({rate, int(threads), {}, {}, {}, {}});
  for (int r = 0; r < repeats; ++r) {
    for (Case& c : cases) {
      Figures f =
          run_once(meta, wind, c.rate, c.threads, c.threads > 1 || writer_thread, level, out);
      c.total.push_back(f.total_s);
      c.steps.push_back(f.step_s);
      c.render.push_back(f.render_s / double(f.frames));
      c.write.push_back(f.write_s / double(f.frames));
      c.filament_steps = f.filament_steps;
    }
    std::fprintf(stderr, "bench-disperse: repeat %d of %d done\n", r + 1, repeats);
  }
  for (Case& c : cases) {  // the same seed gives the same filaments for any thread count
    Figures f =
        run_once(meta, wind, c.rate, c.threads, c.threads > 1 || writer_thread, level, out, true);
    c.box_cells = f.box_cells / double(f.frames);
    c.nonzero_cells = f.nonzero_cells / double(f.frames);
  }
  std::printf(
      "| rate [1/s] | threads | whole run, median [s] | min [s] | motion [s] | us per "
      "filament-step | render [ms/frame] | waiting for the writer [ms/frame] | cutoff-box cells "
      "[M/frame] | non-zero cells [k/frame] |%s\n",
      gaden.empty() ? "" : " GADEN [s] | ours / GADEN |");
  std::printf("|---|---|---|---|---|---|---|---|---|---|%s\n", gaden.empty() ? "" : "---|---|");
  for (const Case& c : cases) {
    double total = median(c.total), motion = median(c.steps);
    std::printf("| %.0f | %d | %.3f | %.3f | %.3f | %.3f | %.2f | %.2f | %.2f | %.1f |", c.rate,
                c.threads, total, *std::min_element(c.total.begin(), c.total.end()), motion,
                motion / double(c.filament_steps) * 1e6, median(c.render) * 1e3,
                median(c.write) * 1e3, c.box_cells * 1e-6, c.nonzero_cells * 1e-3);
    auto it = gaden.find({int(c.rate), c.threads});
    if (it != gaden.end()) std::printf(" %.3f | %.2f |", it->second, total / it->second);
    std::printf("\n");
  }
  std::filesystem::remove(out);
  std::filesystem::path xdmf = out;
  std::filesystem::remove(xdmf.replace_extension(".xdmf"));
  return 0;
}
