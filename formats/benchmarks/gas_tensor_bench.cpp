// Figures for the gas-tensor format on a realistic plume: size against raw float32, write and
// full-read throughput, and the cost of random point queries cold and cached. Prints medians of
// repeated runs, with a plain binary file of the same frames as the baseline of the same run.
//
//   build/bin/bench-gas-tensor [--frames 70] [--repeats 5] [--dir /tmp]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/field_sampler.hpp"

using namespace autogdm;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

uint64_t next(uint64_t& s) {
  s ^= s << 13;
  s ^= s >> 7;
  s ^= s << 17;
  return s;
}
double uniform(uint64_t& s) {
  return double(next(s) >> 11) * 0x1.0p-53;
}
double normal(uint64_t& s) {
  return std::sqrt(-2 * std::log(uniform(s) + 1e-300)) * std::cos(6.283185307 * uniform(s));
}

// A meandering plume of Gaussian puffs released 10 per second from (2, 5, 0.5) m into a 0.5 m/s
// wind along x, each cut at 3 sigma: smooth, sparse, with float values of every mantissa.
std::vector<float> plume_frame(const Grid3& g, int t) {
  std::vector<float> frame(g.cells(), 0.0f);
  uint64_t seed = 0x9e3779b97f4a7c15ULL;
  for (int released = 0; released < t * 10; ++released) {
    double age = t - released / 10.0;
    double x = 2 + 0.5 * age;
    double y = 5 + 0.4 * std::sin(0.3 * (t - age)) + 0.08 * std::sqrt(age) * normal(seed);
    double z = 0.5 + 0.05 * std::sqrt(age) * normal(seed);
    double sigma = std::sqrt(0.004 + 0.0006 * age);
    double amplitude = 5e-3 / (sigma * sigma * sigma);
    double reach = 3 * sigma;
    int i0 = std::max(0, int((x - reach) / g.cell)),
        i1 = std::min(g.nx - 1, int((x + reach) / g.cell));
    int j0 = std::max(0, int((y - reach) / g.cell)),
        j1 = std::min(g.ny - 1, int((y + reach) / g.cell));
    int k0 = std::max(0, int((z - reach) / g.cell)),
        k1 = std::min(g.nz - 1, int((z + reach) / g.cell));
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          double dx = (i + 0.5) * g.cell - x, dy = (j + 0.5) * g.cell - y,
                 dz = (k + 0.5) * g.cell - z;
          double d2 = dx * dx + dy * dy + dz * dz;
          if (d2 > reach * reach) continue;
          frame[g.index(i, j, k)] += float(amplitude * std::exp(-d2 / (2 * sigma * sigma)));
        }
  }
  return frame;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 70, repeats = 5;
  fs::path dir = fs::temp_directory_path();
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--dir")) dir = argv[i + 1];
  }
  FieldMetadata meta;
  meta.kind = FieldKind::kGas;
  meta.grid = {0.1, {0, 0, 0}, 100, 100, 20};
  meta.occupancy.assign(meta.grid.cells(), kCellFree);
  meta.gas = "ethanol";
  meta.sources = {{"point", {2, 5, 0.5}, {0, 0, 0}}};
  std::vector<std::vector<float>> plume;
  size_t nonzero = 0;
  for (int t = 0; t < frames; ++t) {
    plume.push_back(plume_frame(meta.grid, t));
    nonzero +=
        std::count_if(plume.back().begin(), plume.back().end(), [](float v) { return v != 0; });
  }
  double raw_mb = double(frames) * double(meta.grid.cells()) * 4 / 1e6;
  std::printf(
      "plume: %d x %d x %d cells, %d frames, %.1f MB raw float32, %.2f %% of cells non-zero\n",
      meta.grid.nx, meta.grid.ny, meta.grid.nz, frames, raw_mb,
      100.0 * double(nonzero) / (double(frames) * double(meta.grid.cells())));

  fs::path h5 = dir / ("bench-gas-" + std::to_string(::getpid()) + ".h5");
  fs::path raw = dir / ("bench-gas-" + std::to_string(::getpid()) + ".raw");
  std::vector<double> write_s, raw_write_s;
  for (int r = 0; r < repeats; ++r) {
    auto start = Clock::now();
    {
      FieldWriter writer(h5, meta);
      for (int t = 0; t < frames; ++t) writer.append_frame(t, plume[size_t(t)]);
      writer.finish();
    }
    write_s.push_back(seconds_since(start));
    start = Clock::now();
    {
      std::ofstream out(raw, std::ios::binary);
      for (const auto& f : plume)
        out.write(reinterpret_cast<const char*>(f.data()), std::streamsize(f.size() * 4));
    }
    raw_write_s.push_back(seconds_since(start));
  }
  double file_mb = double(fs::file_size(h5)) / 1e6;
  std::printf("file: %.3f MB, %.1fx smaller than raw float32 (lossless)\n", file_mb,
              raw_mb / file_mb);
  std::printf(
      "write: median %.3f s = %.0f MB/s of raw data (baseline plain binary write: %.0f MB/s)\n",
      median(write_s), raw_mb / median(write_s), raw_mb / median(raw_write_s));

  std::vector<double> read_s, raw_read_s;
  bool identical = true;
  for (int r = 0; r < repeats; ++r) {
    FieldFile file(h5);
    auto start = Clock::now();
    for (int t = 0; t < frames; ++t) {
      std::vector<float> frame = file.read_frame(size_t(t));
      if (r == 0 && frame != plume[size_t(t)]) identical = false;
    }
    read_s.push_back(seconds_since(start));
    start = Clock::now();
    std::ifstream in(raw, std::ios::binary);
    std::vector<float> buffer(meta.grid.cells());
    for (int t = 0; t < frames; ++t)
      in.read(reinterpret_cast<char*>(buffer.data()), std::streamsize(buffer.size() * 4));
    raw_read_s.push_back(seconds_since(start));
  }
  std::printf(
      "full read (decompress + Fletcher-32 verify, one thread): median %.3f s = %.0f MB/s "
      "decompressed "
      "(baseline plain binary read: %.0f MB/s); values %s\n",
      median(read_s), raw_mb / median(read_s), raw_mb / median(raw_read_s),
      identical ? "identical" : "DIFFER");

  auto file = std::make_shared<FieldFile>(h5);
  uint64_t seed = 12345;
  auto random_point = [&](double& x, double& y, double& z, double& t) {
    x = uniform(seed) * 10;
    y = uniform(seed) * 10;
    z = uniform(seed) * 2;
    t = uniform(seed) * (frames - 1);
  };
  // Cold: a cache of one frame and a new random frame each time, so every query decodes a frame.
  std::vector<double> cold_us;
  {
    FieldSampler sampler(file, 1);
    for (int q = 0; q < 3 * repeats; ++q) {
      double x, y, z, t;
      random_point(x, y, z, t);
      t = double((q * 37) % frames);
      auto start = Clock::now();
      volatile float v = sampler.value(x, y, z, t, TimeMode::kHold);
      (void)v;
      cold_us.push_back(seconds_since(start) * 1e6);
    }
  }
  std::vector<double> cached_ns;
  {
    FieldSampler sampler(file);
    sampler.load_all();
    for (int r = 0; r < repeats; ++r) {
      const int queries = 1'000'000;
      double sum = 0;
      auto start = Clock::now();
      for (int q = 0; q < queries; ++q) {
        double x, y, z, t;
        random_point(x, y, z, t);
        sum += sampler.value(x, y, z, t, TimeMode::kHold);
      }
      cached_ns.push_back(seconds_since(start) * 1e9 / queries);
      if (sum < 0) std::printf("impossible\n");
    }
  }
  std::printf(
      "point query: cold (frame decoded) median %.0f us; cached (in memory) median %.0f ns, "
      "trilinear, "
      "hold in time\n",
      median(cold_us), median(cached_ns));
  fs::remove(h5);
  fs::remove(raw);
  fs::path xdmf = h5;
  fs::remove(xdmf.replace_extension(".xdmf"));
  return identical ? 0 : 1;
}
