// The filament engine against the physics it must reproduce, and the disperse stage's contract.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <functional>
#include <iostream>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/sha256.hpp"
#include "autogdm/pipeline/random.hpp"
#include "disperse_stage.hpp"
#include "envgen_stage.hpp"
#include "filament_engine.hpp"
#include "gaussian.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

constexpr double kPi = 3.141592653589793;

struct Box {
  int nx, ny, nz;
  double cell = 0.1;
  std::function<std::array<float, 3>(int, int, int)> wind = [](int, int, int) {
    return std::array<float, 3>{0, 0, 0};
  };
  std::function<uint8_t(int, int, int)> state = [](int, int, int) { return uint8_t(kCellFree); };
};

FieldMetadata wind_meta(const Box& b) {
  FieldMetadata m;
  m.kind = FieldKind::kWind;
  m.grid = {b.cell, {0, 0, 0}, b.nx, b.ny, b.nz};
  m.occupancy.resize(m.grid.cells());
  for (int k = 0; k < b.nz; ++k)
    for (int j = 0; j < b.ny; ++j)
      for (int i = 0; i < b.nx; ++i) m.occupancy[m.grid.index(i, j, k)] = b.state(i, j, k);
  return m;
}

std::vector<float> wind_frame(const Box& b, const FieldMetadata& m) {
  std::vector<float> frame(m.frame_values(), 0.0f);
  for (int k = 0; k < b.nz; ++k)
    for (int j = 0; j < b.ny; ++j)
      for (int i = 0; i < b.nx; ++i) {
        size_t c = m.grid.index(i, j, k);
        if (m.occupancy[c] == kCellSolid) continue;
        auto w = b.wind(i, j, k);
        for (int a = 0; a < 3; ++a) frame[3 * c + a] = w[size_t(a)];
      }
  return frame;
}

void write_wind(const std::filesystem::path& dir, const Box& b) {
  std::filesystem::create_directories(dir);
  FieldMetadata m = wind_meta(b);
  FieldWriter writer(dir / "wind.h5", m);
  writer.append_frame(0, wind_frame(b, m));
  writer.finish();
}

// The winds here are written by the tests, not by solve: --unrecorded-wind says so.
void disperse(const std::filesystem::path& dir,
              std::initializer_list<std::pair<std::string, std::string>> extra) {
  std::vector<std::pair<std::string, std::string>> options(extra);
  options.emplace_back("unrecorded_wind", "true");
  test::run_stage_on(disperse_stage(), dir, options);
}

// Mean of the frames with t in [from, to].
std::vector<double> time_average(const FieldFile& gas, double from, double to) {
  std::vector<double> mean(gas.meta().grid.cells(), 0.0);
  int count = 0;
  for (size_t k = 0; k < gas.frame_count(); ++k) {
    if (gas.times()[k] < from - 1e-9 || gas.times()[k] > to + 1e-9) continue;
    std::vector<float> f = gas.read_frame(k);
    for (size_t c = 0; c < f.size(); ++c) mean[c] += f[c];
    ++count;
  }
  for (double& v : mean) v /= count;
  return mean;
}

// A 6 x 2 x 2 m duct at 0.1 m, uniform wind along x, outlet on the downwind face.
Box duct(double u) {
  Box b{60, 20, 20};
  b.wind = [u](int, int, int) { return std::array<float, 3>{float(u), 0, 0}; };
  b.state = [](int i, int, int) { return uint8_t(i == 59 ? kCellOutlet : kCellFree); };
  return b;
}

}  // namespace

// Slender-plume limit: C(x) = r Q / (2 pi u s^2), s^2 = sigma0^2 + (gamma + 2K) x / u, in ppm
// r ppm0 sqrt(2 pi) sigma0^3 / (u s^2) (cm units); the cross-wind profile is Gaussian with that s.
TEST(Dispersion, UniformWindMatchesSlenderPlumeLimit) {
  test::TempDir dir;
  const double u = 1.0, rate = 400, ppm0 = 100, sigma0 = 10, gamma = 10, K = 0.002;
  write_wind(dir.path(), duct(u));
  disperse(dir.path(), {{"sources", "point:1.05,1.05,1.05"},
                        {"filaments_per_s", "400"},
                        {"sim_time", "40"},
                        {"save_dt", "0.2"},
                        {"diffusivity", "0.002"},
                        {"seed", "3"}});
  FieldFile gas(dir / "gas.h5");
  std::vector<double> mean = time_average(gas, 10, 40);
  const Grid3& g = gas.meta().grid;
  for (double x_m : {1.0, 2.0, 4.0}) {
    int i = int(std::lround((1.05 + x_m) / 0.1 - 0.5));
    double x_cm = ((i + 0.5) * 0.1 - 1.05) * 100;
    double s2 = sigma0 * sigma0 + (gamma + 2 * K * 1e4) * x_cm / (u * 100);
    double expected = rate * ppm0 * std::sqrt(2 * kPi) * std::pow(sigma0, 3) / (u * 100 * s2);
    double measured = mean[g.index(i, 10, 10)];
    EXPECT_NEAR(measured, expected, 0.10 * expected) << "axis at x = " << x_cm << " cm downwind";
    // Cross-wind second moment along y through the axis.
    double sum = 0, moment = 0;
    for (int j = 0; j < g.ny; ++j) {
      double y_cm = ((j + 0.5) * 0.1 - 1.05) * 100;
      double c = mean[g.index(i, j, 10)];
      sum += c;
      moment += c * y_cm * y_cm;
    }
    EXPECT_NEAR(moment / sum, s2, 0.10 * s2) << "cross-wind variance at x = " << x_cm << " cm";
    std::cout << "x " << x_cm << " cm: axis " << measured << " ppm (limit " << expected
              << "), cross-wind s^2 " << moment / sum << " cm^2 (limit " << s2 << ")\n";
    // Gaussian shape: one s off the axis the profile falls to exp(-1/2) within 10 %.
    double s_cells = std::sqrt(s2) / 10;
    int j1 = int(std::lround(10 + s_cells));
    double y1_cm = ((j1 + 0.5) * 0.1 - 1.05) * 100;
    EXPECT_NEAR(mean[g.index(i, j1, 10)] / measured, std::exp(-y1_cm * y1_cm / (2 * s2)), 0.10)
        << "profile shape at x = " << x_cm << " cm";
  }
}

TEST(Dispersion, MassBalanceCountsAndGridIntegral) {
  // Still air in a 4 m cube: after 5 s the filaments are far from the walls, so the grid integral
  // of concentration is the moles alive (less the 0.8 % beyond the 3 sigma box cut).
  Box still{40, 40, 40};
  FilamentParams p;
  p.threads = 2;
  ReleaseSource source{{"point", {2.0, 2.0, 2.0}, {}}, 50};
  FieldMetadata meta = wind_meta(still);
  FilamentEngine engine(meta, p, {source});
  std::vector<float> wind(meta.frame_values(), 0.0f);
  for (int s = 0; s < 50; ++s) engine.step(wind);
  std::vector<float> frame = engine.render();
  double n_air = air_moles_per_cm3(p.temperature_k, p.pressure_atm);
  double cell_cm3 = std::pow(0.1 * 100, 3);
  double moles = 0;
  for (float c : frame) moles += double(c) * 1e-6 * n_air * cell_cm3;
  double alive = double(engine.counts().alive) * engine.moles_per_filament();
  double box_fraction = std::pow(std::erf(3 / std::sqrt(2.0)), 3);
  EXPECT_EQ(engine.counts().released, 250u);
  EXPECT_NEAR(moles, alive * box_fraction, 0.02 * alive);
  EXPECT_NEAR(moles, alive, 0.02 * alive);
  std::cout << "grid integral " << moles << " mol, alive " << alive << " mol (ratio "
            << moles / alive << ")\n";

  // With wind and an outlet: every filament released is alive or left through the outlet.
  test::TempDir dir;
  write_wind(dir.path(), duct(1.5));
  disperse(dir.path(),
           {{"sources", "point:1,1,1;sphere:2,1.5,0.5,0.2"}, {"sim_time", "12"}, {"seed", "5"}});
  Json result = read_json_file(dir / "env.json")["stages"]["disperse"]["result"];
  EXPECT_GT(result["removed_at_outlet"].get<uint64_t>(), 0u);
  EXPECT_EQ(result["released"].get<uint64_t>(),
            result["alive_at_end"].get<uint64_t>() + result["removed_at_outlet"].get<uint64_t>());
  EXPECT_EQ(result["released"].get<uint64_t>(),
            2u * 100u * 12u);  // two sources, 100 per second each
}

TEST(Dispersion, NoGasInWallsNorBehindAClosedWall) {
  auto run = [](bool gap) {
    Box b{40, 20, 20};
    b.wind = [](int, int, int) { return std::array<float, 3>{0.5f, 0, 0}; };
    b.state = [gap](int i, int j, int k) {
      if (i == 20 && !(gap && j >= 8 && j < 12 && k >= 8 && k < 12)) return uint8_t(kCellSolid);
      return uint8_t(kCellFree);
    };
    test::TempDir dir;
    write_wind(dir.path(), b);
    disperse(dir.path(), {{"sources", "point:1.55,1.05,1.05"}, {"sim_time", "20"}, {"seed", "2"}});
    FieldFile gas(dir / "gas.h5");
    double beyond = 0, in_walls = 0;
    for (size_t k = 0; k < gas.frame_count(); ++k) {
      std::vector<float> f = gas.read_frame(k);
      for (int z = 0; z < 20; ++z)
        for (int y = 0; y < 20; ++y)
          for (int x = 0; x < 40; ++x) {
            size_t c = gas.meta().grid.index(x, y, z);
            if (gas.meta().occupancy[c] == kCellSolid) in_walls += f[c];
            if (x > 20) beyond += f[c];
          }
    }
    return std::pair{beyond, in_walls};
  };
  auto [closed_beyond, closed_walls] = run(false);
  EXPECT_EQ(closed_beyond, 0.0);
  EXPECT_EQ(closed_walls, 0.0);
  auto [open_beyond, open_walls] = run(true);
  EXPECT_GT(open_beyond, 0.0);  // the same setup with a hole does leak: the test can fail
  EXPECT_EQ(open_walls, 0.0);
}

TEST(Dispersion, HalvingDtChangesTheMeanFieldLittle) {
  // A sheared wind, so dt matters for advection too; the random walk's variance grows with time,
  // not with the number of steps.
  Box b = duct(0);
  b.wind = [](int, int j, int) { return std::array<float, 3>{float(0.6 + 0.04 * j), 0, 0}; };
  std::vector<double> fields[2];
  const char* dts[2] = {"0.1", "0.05"};
  for (int r = 0; r < 2; ++r) {
    test::TempDir dir;
    write_wind(dir.path(), b);
    disperse(dir.path(), {{"sources", "point:1.05,1.05,1.05"},
                          {"filaments_per_s", "500"},
                          {"sim_time", "40"},
                          {"save_dt", "0.5"},
                          {"dt", dts[r]},
                          {"seed", std::to_string(11 + r)}});
    FieldFile gas(dir / "gas.h5");
    fields[r] = time_average(gas, 10, 40);
  }
  double diff = 0, norm = 0;
  for (size_t c = 0; c < fields[0].size(); ++c) {
    diff += std::abs(fields[0][c] - fields[1][c]);
    norm += std::abs(fields[0][c]);
  }
  EXPECT_LT(diff / norm, 0.05);
  std::cout << "relative L1 between dt 0.1 s and 0.05 s: " << diff / norm << "\n";
}

TEST(Dispersion, SameSeedSameFramesForAnyThreadCount) {
  test::TempDir a, b;
  Box box = duct(0.8);
  box.state = [](int i, int j, int k) {
    if (i == 30 && j < 14 && k < 16)
      return uint8_t(kCellSolid);  // a wall to slide along and hide behind
    return uint8_t(i == 59 ? kCellOutlet : kCellFree);
  };
  write_wind(a.path(), box);
  write_wind(b.path(), box);
  disperse(a.path(), {{"threads", "1"}, {"sim_time", "15"}, {"seed", "9"}});
  disperse(b.path(), {{"threads", "2"}, {"sim_time", "15"}, {"seed", "9"}});
  FieldFile one(a / "gas.h5"), two(b / "gas.h5");
  ASSERT_EQ(one.frame_count(), two.frame_count());
  for (size_t k = 0; k < one.frame_count(); ++k)
    EXPECT_EQ(one.read_frame(k), two.read_frame(k)) << "frame " << k;
  EXPECT_EQ(one.meta().sources[0].position, two.meta().sources[0].position);
  test::TempDir c;
  write_wind(c.path(), box);
  disperse(c.path(), {{"threads", "2"}, {"sim_time", "15"}, {"seed", "10"}});
  EXPECT_NE(FieldFile(c / "gas.h5").read_frame(10), one.read_frame(10));
}

// Buoyancy: a filament drifts at g (1 - SG) X(t) tau, X its centre mole fraction, which falls as
// (sigma0 / sigma(t))^3. Without wind and noise the drift is the sum of that velocity over steps.
TEST(Dispersion, ThreeThreadsRenderTheFramesOfOne) {
  // Three lanes of unequal runs of filaments and bands dealt three ways (render's passes), with a
  // wall in the way, against one thread; enough filaments that rendering goes parallel.
  test::TempDir a, b;
  Box box = duct(0.8);
  box.state = [](int i, int j, int k) {
    if (i == 30 && j < 14 && k < 16) return uint8_t(kCellSolid);
    return uint8_t(i == 59 ? kCellOutlet : kCellFree);
  };
  write_wind(a.path(), box);
  write_wind(b.path(), box);
  disperse(a.path(),
           {{"threads", "1"}, {"sim_time", "8"}, {"seed", "4"}, {"filaments_per_s", "300"}});
  disperse(b.path(),
           {{"threads", "3"}, {"sim_time", "8"}, {"seed", "4"}, {"filaments_per_s", "300"}});
  FieldFile one(a / "gas.h5"), three(b / "gas.h5");
  ASSERT_EQ(one.frame_count(), three.frame_count());
  ASSERT_GE(one.frame_count(), 8u);
  for (size_t k = 0; k < one.frame_count(); ++k)
    EXPECT_EQ(one.read_frame(k), three.read_frame(k)) << "frame " << k;
  // Hundreds alive in the later frames, past the 256 from which rendering takes every thread.
  Json record = read_json_file(b / "env.json")["stages"]["disperse"]["result"];
  EXPECT_GT(record["alive_at_end"].get<int>(), 500) << record.dump();
  std::vector<float> last = three.read_frame(three.frame_count() - 1);
  EXPECT_GT(*std::max_element(last.begin(), last.end()), 0.0f);
}

TEST(Dispersion, BuoyantDriftFollowsTheFilamentsDilution) {
  Box still{20, 20, 40};
  FieldMetadata meta = wind_meta(still);
  FilamentParams p;
  p.diffusivity_m2_per_s = 0;
  p.buoyancy = true;
  p.specific_gravity = 1.59;  // ethanol: sinks
  p.ppm0 = 1e5;               // a 10 % plume, so the drift is large enough to measure
  FilamentEngine engine(meta, p, {{{"point", {1.0, 1.0, 3.0}, {}}, 10}});
  std::vector<float> wind(meta.frame_values(), 0.0f);
  double expected = 0;
  for (int n = 0; n < 10; ++n) {
    double age = n * p.dt_s;
    double ratio = std::pow(
        p.sigma0_cm * p.sigma0_cm / (p.sigma0_cm * p.sigma0_cm + p.gamma_cm2_per_s * age), 1.5);
    expected +=
        9.80665 * (1 - p.specific_gravity) * p.ppm0 * 1e-6 * ratio * p.buoyancy_time_s * p.dt_s;
    engine.step(wind);
  }
  const Filament& first = engine.filaments().front();
  EXPECT_EQ(first.id, 0u);
  EXPECT_NEAR(first.z - 3.0, expected, 1e-12);
  EXPECT_LT(expected, -0.3);  // sinks about 0.5 m in the first second
  EXPECT_EQ(first.x, 1.0);
  p.specific_gravity = 0.554;  // methane: rises
  FilamentEngine light(meta, p, {{{"point", {1.0, 1.0, 1.0}, {}}, 10}});
  for (int n = 0; n < 10; ++n) light.step(wind);
  EXPECT_GT(light.filaments().front().z, 1.2);
}

TEST(Dispersion, FastWindIsSubSteppedAndStaysOutOfWalls) {
  Box b{40, 10, 10};
  b.wind = [](int, int, int) { return std::array<float, 3>{8.0f, 0, 0}; };  // 0.8 m per 0.1 s step
  b.state = [](int i, int, int) { return uint8_t(i == 25 ? kCellSolid : kCellFree); };
  FieldMetadata meta = wind_meta(b);
  FilamentParams p;
  FilamentEngine engine(meta, p, {{{"point", {0.55, 0.55, 0.55}, {}}, 100}});
  engine.plan_substeps(8.0);
  EXPECT_EQ(engine.substeps(), 8);  // one wind sample per cell of travel
  std::vector<float> wind = wind_frame(b, meta);
  for (int s = 0; s < 30; ++s) engine.step(wind);
  for (const Filament& f : engine.filaments())
    EXPECT_LT(f.x, 2.5) << "a filament tunnelled through the wall";
}

// The ziggurat's draws against the standard normal: moments, the tail beyond the ziggurat's
// base (drawn by its own method) and every bin of width 0.2 within 4 sigma, each within 5 standard
// errors of its expected count.
TEST(Dispersion, ZigguratDrawsAreStandardNormal) {
  uint64_t state = 12345;
  auto bits = [&] { return splitmix64(state); };
  const int n = 4'000'000, bins = 40;
  double sum = 0, sum2 = 0, sum4 = 0;
  int64_t tail = 0;
  std::vector<int64_t> counts(bins, 0);
  for (int d = 0; d < n; ++d) {
    double x = ziggurat_normal(bits);
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
    tail += std::abs(x) > kZigguratR;
    int bin = int(std::floor((x + 4) / 0.2));
    if (bin >= 0 && bin < bins) ++counts[size_t(bin)];
  }
  EXPECT_NEAR(sum / n, 0, 5 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 1, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum4 / n, 3, 5 * std::sqrt(96.0 / n));
  auto cdf = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  double tail_expected = n * std::erfc(kZigguratR / std::sqrt(2.0));
  EXPECT_NEAR(double(tail), tail_expected, 5 * std::sqrt(tail_expected));
  for (int b = 0; b < bins; ++b) {
    double expected = n * (cdf(-4 + 0.2 * (b + 1)) - cdf(-4 + 0.2 * b));
    EXPECT_NEAR(double(counts[size_t(b)]), expected, 5 * std::sqrt(expected) + 1) << "bin " << b;
  }
}

// Filaments released on one side of a wall whose cells touch only at corners or edges (a
// staircase): the free cells of the two sides are not face-connected, so no filament may end on
// the far side. Returns how many did, out of how many were released.
std::pair<size_t, uint64_t> staircase_crossings(const Box& b, std::array<double, 3> source) {
  FieldMetadata meta = wind_meta(b);
  const Grid3& g = meta.grid;
  // The free cells reachable from the source's cell through faces: "this side".
  std::vector<uint8_t> side(g.cells(), 0);
  auto cell_of = [&](double v) { return int(std::floor(v / g.cell)); };
  int s[3] = {cell_of(source[0]), cell_of(source[1]), cell_of(source[2])};
  std::vector<std::array<int, 3>> todo{{s[0], s[1], s[2]}};
  side[g.index(s[0], s[1], s[2])] = 1;
  size_t reached = 1, free_cells = 0;
  for (uint8_t o : meta.occupancy) free_cells += o != kCellSolid;
  while (!todo.empty()) {
    auto c = todo.back();
    todo.pop_back();
    for (int a = 0; a < 3; ++a)
      for (int d : {-1, 1}) {
        auto n = c;
        n[size_t(a)] += d;
        if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= g.nx || n[1] >= g.ny || n[2] >= g.nz)
          continue;
        size_t index = g.index(n[0], n[1], n[2]);
        if (side[index] || meta.occupancy[index] == kCellSolid) continue;
        side[index] = 1;
        ++reached;
        todo.push_back(n);
      }
  }
  EXPECT_LT(reached + 100, free_cells) << "the wall does not separate two sides";
  FilamentParams p;
  p.diffusivity_m2_per_s = 0.01;
  p.seed = 3;
  FilamentEngine engine(meta, p, {{{"point", source, {}}, 200}});
  engine.plan_substeps(0.6);
  std::vector<float> wind = wind_frame(b, meta);
  for (int n = 0; n < 300; ++n) engine.step(wind);
  size_t crossed = 0;
  for (const Filament& f : engine.filaments()) {
    size_t index = g.index(cell_of(f.x), cell_of(f.y), cell_of(f.z));
    crossed += !side[index];
  }
  return {crossed, engine.counts().released};
}

TEST(Dispersion, NoFilamentSlipsThroughAStaircaseWall) {
  // One-cell staircases at 45 degrees in x-y, x-z and y-z, the wind blowing into them.
  struct Plane {
    const char* name;
    int a, b;  // the staircase's two axes; the third is extruded
  };
  for (Plane plane : {Plane{"x-y", 0, 1}, Plane{"x-z", 0, 2}, Plane{"y-z", 1, 2}}) {
    Box b{24, 24, 24};
    b.state = [plane](int i, int j, int k) {
      int c[3] = {i, j, k};
      return uint8_t(c[plane.a] == c[plane.b] ? kCellSolid : kCellFree);
    };
    b.wind = [plane](int, int, int) {
      std::array<float, 3> w{0, 0, 0};
      w[size_t(plane.a)] = 0.4f;  // from the side where the second axis is larger
      w[size_t(plane.b)] = -0.4f;
      return w;
    };
    std::array<double, 3> source{1.25, 1.25, 1.25};
    source[size_t(plane.a)] = 0.45;
    source[size_t(plane.b)] = 1.85;
    auto [crossed, released] = staircase_crossings(b, source);
    EXPECT_EQ(crossed, 0u) << plane.name << ": " << crossed << " of " << released;
    EXPECT_GT(released, 5000u);
  }
  // Walls of thickness one at 45 and 30 degrees across the x-y plane, extruded in z.
  for (double degrees : {45.0, 30.0}) {
    double slope = std::tan(degrees * kPi / 180);
    Box b{40, 40, 6};
    b.state = [slope](int i, int j, int) {
      return uint8_t(j == int(std::floor(i * slope + 0.5)) + 6 ? kCellSolid : kCellFree);
    };
    float nx = float(std::sin(degrees * kPi / 180)), ny = float(-std::cos(degrees * kPi / 180));
    b.wind = [nx, ny](int, int, int) { return std::array<float, 3>{0.5f * nx, 0.5f * ny, 0}; };
    auto [crossed, released] = staircase_crossings(b, {0.55, 1.55, 0.35});
    EXPECT_EQ(crossed, 0u) << degrees << " degrees: " << crossed << " of " << released;
  }
}

TEST(Dispersion, BadInputsAreRefused) {
  test::TempDir dir;
  EXPECT_TRUE(has(error_of([&] { disperse(dir.path(), {}); }), "wind.h5: file does not exist"));
  write_wind(dir.path(), duct(1.0));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"sources", "point:9,1,1"}});
                  }),
                  "outside the domain"));
  Box walled = duct(1.0);
  walled.state = [](int i, int, int) { return uint8_t(i < 5 ? kCellSolid : kCellFree); };
  test::TempDir w;
  write_wind(w.path(), walled);
  EXPECT_TRUE(has(error_of([&] {
                    disperse(w.path(), {{"sources", "point:0.2,1,1"}});
                  }),
                  "inside a wall"));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"filaments_per_s", "0"}});
                  }),
                  "--filaments-per-s"));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"filaments_per_s", "1e12"}});
                  }),
                  "--filaments-per-s 1e+12 is out of range: allowed is > 0 and <= 100000"));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"filaments_per_s", "50000"}, {"sim_time", "5000"}});
                  }),
                  "would release 2.5e+08 filaments; at most 5e7"));
  // The bound is on sources x rate x time (issue 35 item 3): a billion random sources at the
  // default rate are refused before anything is placed.
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"sources", "random:1000000000"}});
                  }),
                  "from 1e+09 sources would release 7e+12 filaments; at most 5e7"));
  // And on grid cells x frames: the size of the gas.h5 before compression.
  EXPECT_TRUE(
      has(error_of([&] {
            disperse(dir.path(), {{"dt", "0.001"}, {"save_dt", "0.001"}, {"sim_time", "100000"}});
          }),
          "GB of concentration before compression, more than the 100 GB"));
  EXPECT_TRUE(has(error_of([&] { disperse(dir.path(), {{"sigma0_cm", "-1"}}); }), "--sigma0-cm"));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"save_dt", "0.25"}});
                  }),
                  "whole number of --dt"));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"gas", "unobtainium"}});
                  }),
                  "--gas 'unobtainium'"));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"sources", "cone:1,1,1"}});
                  }),
                  "not point, sphere"));
  EXPECT_FALSE(std::filesystem::exists(dir / "gas.h5"));

  // A run that would release nothing (issue 35 item 4) is refused and keeps the previous gas.h5,
  // byte for byte: up front when even the expected count is below one, after the run when the
  // release drew none.
  disperse(dir.path(), {{"sim_time", "2"}, {"save_dt", "1"}});
  const std::string good = test::read_text(dir / "gas.h5");
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"filaments_per_s", "1e-300"}});
                  }),
                  "less than one, an empty plume; refused"));
  EXPECT_TRUE(has(error_of([&] {
                    disperse(dir.path(), {{"filaments_per_s", "0.5"},
                                          {"sim_time", "2"},
                                          {"save_dt", "1"},
                                          {"poisson_release", "true"},
                                          {"seed", "1"}});
                  }),
                  "released no filament in 2 s"));
  EXPECT_EQ(test::read_text(dir / "gas.h5"), good);

  // A missing or wiped record never lifts the input check (issue 35 item 5): a wind.h5 that no
  // solve or import record vouches for is refused, naming the file and --unrecorded-wind, and the
  // previous gas.h5 stays byte for byte; with the option it is used and gas.h5 says so.
  auto unvouched = [&] {
    return error_of([&] {
      test::run_stage_on(disperse_stage(), dir.path(), {{"sim_time", "2"}, {"save_dt", "1"}});
    });
  };
  for (const char* record : {"", "{}", "{\"stages\": {}}", "{\"import\": {\"format\": \"x\"}}"}) {
    if (*record)
      std::ofstream(dir / "env.json") << record;
    else
      std::filesystem::remove(dir / "env.json");
    std::string why = unvouched();
    EXPECT_TRUE(has(why, (dir / "wind.h5").string() + ": nothing in")) << record << ": " << why;
    EXPECT_TRUE(has(why, "--unrecorded-wind")) << why;
    EXPECT_EQ(test::read_text(dir / "gas.h5"), good) << record;
  }
  std::filesystem::remove(dir / "env.json");
  disperse(dir.path(), {{"sim_time", "2"}, {"save_dt", "1"}});
  EXPECT_TRUE(FieldFile(dir / "gas.h5").meta().provenance.contains("wind_unrecorded"));
  // An import that lists wind.h5 among its outputs vouches for it.
  write_json_file(dir / "env.json",
                  {{"import", {{"outputs", {{"wind.h5", sha256_file_hex(dir / "wind.h5")}}}}}});
  EXPECT_EQ(unvouched(), "no error");
  EXPECT_FALSE(FieldFile(dir / "gas.h5").meta().provenance.contains("wind_unrecorded"));
  std::filesystem::remove(dir / "env.json");
  std::filesystem::remove(dir / "gas.h5");
  std::filesystem::remove(dir / "gas.xdmf");

  // NaN in a wind file written by someone else.
  hid_t file = H5Fopen((dir / "wind.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  hid_t data = H5Dopen2(file, "wind", H5P_DEFAULT);
  hid_t space = H5Dget_space(data);
  hsize_t start[5] = {0, 3, 4, 5, 1}, count[5] = {1, 1, 1, 1, 1};
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hid_t one = H5Screate_simple(5, count, nullptr);
  float nan = std::nanf("");
  H5Dwrite(data, H5T_NATIVE_FLOAT, one, space, H5P_DEFAULT, &nan);
  H5Sclose(one);
  H5Sclose(space);
  H5Dclose(data);
  H5Fclose(file);
  restamp_field_check(dir / "wind.h5");  // as another writer would have left it: whole, with NaN
  std::string message = error_of([&] { disperse(dir.path(), {}); });
  EXPECT_TRUE(has(message, "non-finite velocity at cell (x 5, y 4, z 3)")) << message;
  EXPECT_FALSE(std::filesystem::exists(dir / "gas.h5"));

  // A wind grid that is not the environment's.
  test::TempDir env;
  {
    OptionSet o("envgen");
    envgen_stage().declare(o);
    o.set_text("out", env.path().string(), OptionSource::kCommandLine);
    envgen_stage().resolve(o);
    Log log("envgen");
    run_stage(envgen_stage(), o, log);
  }
  write_wind(env.path(), duct(1.0));
  std::string mismatch = error_of([&] { disperse(env.path(), {}); });
  EXPECT_TRUE(has(mismatch, "does not match the environment's occupancy, 100 x 100 cells"))
      << mismatch;
}

}  // namespace autogdm

namespace autogdm {
namespace {

// GADEN's looping rule (filament_simulator: allow_looping, loop_from_step): the frames in order,
// then back to loop_from and on to the last, for ever; without looping the last frame held.
TEST(Dispersion, WindFramesFollowGadensLoopingRule) {
  const std::vector<double> times = {0, 1, 2, 3};
  auto sequence = [&](bool loop, size_t from) {
    std::vector<size_t> seen;
    for (int s = 0; s < 12; ++s) seen.push_back(wind_frame_index(times, s + 0.5, loop, from));
    return seen;
  };
  EXPECT_EQ(sequence(true, 0), (std::vector<size_t>{0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3}));
  EXPECT_EQ(sequence(true, 1), (std::vector<size_t>{0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2}));
  EXPECT_EQ(sequence(true, 3), (std::vector<size_t>{0, 1, 2, 3, 3, 3, 3, 3, 3, 3, 3, 3}));
  EXPECT_EQ(sequence(false, 1), (std::vector<size_t>{0, 1, 2, 3, 3, 3, 3, 3, 3, 3, 3, 3}));
  // Frames that start later than 0 (a spun-up transient): the same, from the first frame's time.
  const std::vector<double> late = {5, 5.5, 6};
  EXPECT_EQ(wind_frame_index(late, 0.2, true, 1), 0u);
  EXPECT_EQ(wind_frame_index(late, 1.6, true, 1), 1u);  // 1.5 s in: past the first pass
  EXPECT_EQ(wind_frame_index(late, 2.1, true, 1), 2u);
  EXPECT_EQ(wind_frame_index({0}, 99, true, 0), 0u);
}

}  // namespace
}  // namespace autogdm
