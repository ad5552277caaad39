// autogdm import swarmulator on small hand-written environments in the Swarmulator format, and on
// bad input. (The real rand_env_1 comparison is a benchmark run; see docs/benchmark.md.)
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "controllers/builtin.hpp"
#include "sim/sim_options.hpp"
#include "sim/simulator.hpp"
#include "sim/world.hpp"
#include "swarmulator_fixture.hpp"
#include "swarmulator_import.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;
using test::TempDir;
namespace fs = std::filesystem;

using test::swarmulator::gas_bin;
using test::swarmulator::gas_value;
using test::swarmulator::kCells;
using test::swarmulator::write_environment;
using test::swarmulator::write_text;

TEST(SwarmulatorImport, WritesTheEnvironmentTheSimulatorReads) {
  TempDir dir;
  write_environment(dir / "src");
  ImportReport r = import_swarmulator(dir / "src", dir / "env", false);
  EXPECT_EQ(r.nx, 20);
  EXPECT_EQ(r.frames, 2);
  EXPECT_NEAR(r.cell, 0.1, 1e-12);
  EXPECT_TRUE(r.wind);
  EXPECT_EQ(r.wall_segments, 5);

  FieldFile gas(dir / "env" / "gas.h5");
  const Grid3& g = gas.meta().grid;
  EXPECT_EQ(g.nz, 1);
  EXPECT_NEAR(g.origin[0], -1, 1e-12);
  EXPECT_NEAR(g.origin[2], 0.45, 1e-12);  // one layer centred on the source's height
  // The source is the gas data's location plus the walls' lower-left corner.
  EXPECT_NEAR(gas.meta().sources[0].position[0], -0.45, 1e-6);
  EXPECT_NEAR(gas.meta().sources[0].position[1], 0.55, 1e-6);
  // gas_data.bin's values (not the frames'), 1e-3 ppm -> ppm, x index outer.
  std::vector<float> f1 = gas.read_frame(1);
  EXPECT_NEAR(f1[g.index(3, 4, 0)], gas_value(1, 3, 4) * 1e-3, 1e-6);
  EXPECT_NEAR(f1[g.index(17, 2, 0)], gas_value(1, 17, 2) * 1e-3, 1e-6);
  // The wind from the GADEN frames' lowest layer.
  FieldFile wind(dir / "env" / "wind.h5");
  std::vector<float> w0 = wind.read_frame(0);
  EXPECT_NEAR(w0[g.index(3, 4, 0) * 3], 0.5, 1e-6);
  EXPECT_NEAR(w0[g.index(3, 4, 0) * 3 + 1], -0.25, 1e-6);
  EXPECT_NEAR(w0[g.index(6, 6, 0) * 3], 0, 1e-9);

  // Single-line walls close the cell beside them; the spur at x = 0 closes column 9 above y = 0.
  OccupancyGrid occ = read_occupancy_png(dir / "env" / "occupancy.png");
  EXPECT_FALSE(occ.is_free(0, 10));
  EXPECT_FALSE(occ.is_free(19, 10));
  EXPECT_FALSE(occ.is_free(9, 15));
  EXPECT_TRUE(occ.is_free(9, 5));
  EXPECT_TRUE(occ.is_free(10, 15));

  // Spawns: agent k at point k, yaw = pi/2 - compass heading; the free points as candidates.
  World world = load_world(dir / "env", {});
  EXPECT_TRUE(world.line_walls);
  EXPECT_EQ(world.walls.segments().size(), 5u);
  EXPECT_NEAR(world.arena_max.x, 1, 1e-12);
  ASSERT_EQ(world.env_spawns.size(), 2u);
  EXPECT_NEAR(world.env_spawns[0].heading, M_PI / 2, 1e-9);
  EXPECT_NEAR(world.env_spawns[1].heading, 0, 1e-9);
  EXPECT_NEAR(world.env_spawns[1].position.x, -0.5, 1e-12);
  EXPECT_EQ(world.spawn_candidates.size(), 3u);
  EXPECT_TRUE(fs::exists(dir / "env" / "env.json"));
}

TEST(SwarmulatorImport, SpawnsComeFromTheFreePointsOrTheFixedPoints) {
  TempDir dir;
  write_environment(dir / "src");
  import_swarmulator(dir / "src", dir / "env", false);
  World world = load_world(dir / "env", {});
  SimOptions o;
  o.spawns = "auto";
  o.spawn_min_gap = 0.8;
  // Three free points 1 m or more apart: every draw uses all three, in some order.
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    std::vector<Spawn> s = spawns_for(world, o, seed);
    ASSERT_EQ(s.size(), 3u);
    for (const Spawn& a : s) {
      bool candidate = false;
      for (Vec2 c : world.spawn_candidates) candidate = candidate || c == a.position;
      EXPECT_TRUE(candidate);
      EXPECT_LE(std::abs(a.heading), M_PI);
      for (const Spawn& b : s) {
        if (&a != &b) {
          EXPECT_GE(norm(a.position - b.position), o.spawn_min_gap);
        }
      }
    }
  }
  o.spawns = "env";
  o.agents = 2;
  std::vector<Spawn> fixed = spawns_for(world, o, 1);
  EXPECT_EQ(fixed[0].position, (Vec2{0.5, -0.5}));
  EXPECT_NEAR(fixed[1].heading, 0, 1e-9);
  o.agents = 3;
  EXPECT_TRUE(has(error_of([&] { spawns_for(world, o, 1); }), "fewer than the 3 agents"));
}

TEST(SwarmulatorImport, FramesAloneGiveGasAndWind) {
  TempDir dir;
  write_environment(dir / "src", false, true);
  ImportReport r = import_swarmulator(dir / "src", dir / "env", false);
  EXPECT_EQ(r.gas_from, "gas_simulations/");
  FieldFile gas(dir / "env" / "gas.h5");
  const Grid3& g = gas.meta().grid;
  std::vector<float> f0 = gas.read_frame(0);
  EXPECT_NEAR(f0[g.index(3, 4, 0)], gas_value(0, 3, 4) * 1e-3, 1e-6);
  EXPECT_NEAR(f0[g.index(5, 5, 0)], 0.007, 1e-6);
  EXPECT_NEAR(f0[g.index(1, 1, 0)], 0, 1e-9);  // cells a frame does not list hold no gas
}

// Walls that lack an outer line (5 of the 10 published complex environments): the gas grid keeps
// the data's own square cells from the walls' lower-left corner, the cells past the walls are
// solid; --gas-grid swarmulator gives what the code's stretched lookup reads at each cell centre.
TEST(SwarmulatorImport, TheGasGridIsTheDatasOwnWhenTheWallsFallShortOfIt) {
  TempDir dir;
  write_environment(dir / "src", true, false);
  // The left wall at x = -0.9 instead of -1: the walls span 1.9 x 2 m over a 2 x 2 m grid.
  write_text(dir / "src" / "walls.txt",
             "-0.9 1.0 1.0 1.0\n-0.9 -1.0 1.0 -1.0\n-0.9 -1.0 -0.9 1.0\n1.0 -1.0 1.0 1.0\n"
             "0.0 1.0 0.0 0.0\n");
  ImportReport r = import_swarmulator(dir / "src", dir / "data", false);
  EXPECT_NEAR(r.cell, 0.1, 1e-12);
  EXPECT_NEAR(r.walls_short_m, 0.1, 1e-9);
  EXPECT_EQ(r.gas_grid, "data");
  FieldFile gas(dir / "data" / "gas.h5");
  const Grid3& g = gas.meta().grid;
  EXPECT_EQ(g.nx, kCells);
  EXPECT_NEAR(g.origin[0], -0.9, 1e-9);
  EXPECT_NEAR(gas.meta().sources[0].position[0], -0.9 + 0.55, 1e-6);
  std::vector<float> f0 = gas.read_frame(0);
  for (int j = 0; j < kCells; ++j) {
    EXPECT_EQ(gas.meta().occupancy[g.index(kCells - 1, j, 0)], kCellSolid) << j;  // past the walls
    EXPECT_NEAR(f0[g.index(18, j, 0)], gas_value(0, 18, j) * 1e-3, 1e-6);
  }
  ImportReport stretched = import_swarmulator(dir / "src", dir / "code", false, "swarmulator");
  EXPECT_EQ(stretched.gas_grid, "swarmulator");
  FieldFile code(dir / "code" / "gas.h5");
  std::vector<float> c0 = code.read_frame(0);
  // Cell 18's centre is 1.85 m from x_min: the code reads index int(1.85 / 1.9 * 20) = 19.
  EXPECT_NEAR(c0[g.index(18, 5, 0)], gas_value(0, 19, 5) * 1e-3, 1e-6);
  EXPECT_NEAR(c0[g.index(3, 5, 0)], gas_value(0, 3, 5) * 1e-3, 1e-6);  // int(0.35 / 1.9 * 20) = 3
  EXPECT_EQ(read_json_file(dir / "code" / "env.json")["import"]["gas_grid"], "swarmulator");

  // Walls and data more than a cell apart cannot both describe one environment.
  write_text(dir / "src" / "walls.txt", "-0.5 0.5 0.5 0.5\n-0.5 -0.5 0.5 -0.5\n");
  std::string why = error_of([&] { import_swarmulator(dir / "src", dir / "half", false); });
  EXPECT_TRUE(has(why, "walls.txt spans 1 x 1 m but")) << why;
  EXPECT_TRUE(has(why, "cannot both describe one environment")) << why;
  EXPECT_FALSE(fs::exists(dir / "half"));
  EXPECT_TRUE(has(error_of([&] { import_swarmulator(dir / "src", dir / "x", false, "stretch"); }),
                  "--gas-grid must be data or swarmulator"));
}

// A GADEN frame whose cells are not square, or whose header lacks the geometry, is refused.
TEST(SwarmulatorImport, TheDatasGeometryIsReadAndChecked) {
  TempDir dir;
  write_environment(dir / "src", false, true);
  std::string frame = test::swarmulator::gaden_frame(0);
  std::string oblong = frame;
  oblong.replace(oblong.find("CellSizes_XYZ[m] 0.1000 0.1000"), 30,
                 "CellSizes_XYZ[m] 0.1000 0.2000");
  write_text(dir / "src" / "gas_simulations" / "iteration_0", test::swarmulator::deflate(oblong));
  std::string why = error_of([&] { import_swarmulator(dir / "src", dir / "env", false); });
  EXPECT_TRUE(has(why, "iteration_0: the gas data's cells are 0.1 x 0.2 m")) << why;
  std::string bare = frame.substr(frame.find('\n') + 1);  // no env_min line
  write_text(dir / "src" / "gas_simulations" / "iteration_0", test::swarmulator::deflate(bare));
  why = error_of([&] { import_swarmulator(dir / "src", dir / "env", false); });
  EXPECT_TRUE(has(why, "iteration_0")) << why;
  EXPECT_FALSE(fs::exists(dir / "env"));
}

TEST(SwarmulatorImport, GasDataAloneGivesNoWindFile) {
  TempDir dir;
  write_environment(dir / "src", true, false);
  ImportReport r = import_swarmulator(dir / "src", dir / "env", false);
  EXPECT_FALSE(r.wind);
  EXPECT_FALSE(fs::exists(dir / "env" / "wind.h5"));
  EXPECT_TRUE(load_world(dir / "env", {}).wind.empty());  // the anemometer has no wind data
}

TEST(SwarmulatorImport, BadInputNamesTheFileAndWritesNothing) {
  auto expect_refused = [](const std::function<void(const fs::path&)>& spoil, const char* file,
                           const char* what) {
    TempDir dir;
    write_environment(dir / "src");
    spoil(dir / "src");
    std::string message = error_of([&] { import_swarmulator(dir / "src", dir / "env", false); });
    EXPECT_TRUE(has(message, file)) << message;
    EXPECT_TRUE(has(message, what)) << message;
    EXPECT_FALSE(fs::exists(dir / "env")) << message;
    for (const auto& e : fs::directory_iterator(dir.path()))
      EXPECT_EQ(e.path().filename().string().find(".env.tmp"), std::string::npos);
  };
  expect_refused(
      [](const fs::path& d) {
        std::string b = gas_bin(2);
        write_text(d / "gas_data.bin", b.substr(0, b.size() / 2));
      },
      "gas_data.bin", "truncated");
  expect_refused([](const fs::path& d) { write_text(d / "walls.txt", "0 0 1 1\n"); }, "walls.txt:1",
                 "diagonal");
  expect_refused([](const fs::path& d) { write_text(d / "walls.txt", "-1 1 1 1\n0 0 1\n"); },
                 "walls.txt:2", "expected x0 y0 x1 y1");
  expect_refused([](const fs::path& d) { fs::remove(d / "walls.txt"); }, "walls.txt", "missing");
  expect_refused(
      [](const fs::path& d) {
        fs::remove(d / "gas_data.bin");
        fs::remove_all(d / "gas_simulations");
      },
      "src", "neither gas_data.bin nor gas_simulations");
  expect_refused(
      [](const fs::path& d) { write_text(d / "gas_simulations" / "iteration_0", "not zlib"); },
      "iteration_0", "zlib");
  expect_refused([](const fs::path& d) { write_text(d / "headings.txt", "0.3\n"); }, "headings.txt",
                 "1 headings for the 2 points");
  // A wall through the source's cell.
  expect_refused(
      [](const fs::path& d) {
        write_text(d / "walls.txt",
                   "-1.0 1.0 1.0 1.0\n-1.0 -1.0 1.0 -1.0\n-1.0 -1.0 -1.0 1.0\n1.0 -1.0 1.0 1.0\n"
                   "-0.4 1.0 -0.4 0.0\n");
      },
      "src", "lies in a wall");
}

TEST(SwarmulatorImport, AnExistingFolderIsKeptUnlessForced) {
  TempDir dir;
  write_environment(dir / "src");
  fs::create_directories(dir / "env");
  write_text(dir / "env" / "mine.txt", "keep");
  EXPECT_TRUE(
      has(error_of([&] { import_swarmulator(dir / "src", dir / "env", false); }), "--force"));
  EXPECT_TRUE(fs::exists(dir / "env" / "mine.txt"));
  import_swarmulator(dir / "src", dir / "env", true);
  EXPECT_FALSE(fs::exists(dir / "env" / "mine.txt"));
  EXPECT_TRUE(fs::exists(dir / "env" / "gas.h5"));
}

TEST(SwarmulatorImport, DamagedLineWallsOrSpawnFilesAreNamedWhenLoaded) {
  TempDir dir;
  write_environment(dir / "src");
  import_swarmulator(dir / "src", dir / "env", false);
  auto refused = [&](const char* file, const std::string& text, const char* what) {
    std::string keep = read_file_bytes(dir / "env" / file);
    write_text(dir / "env" / file, text);
    std::string message = error_of([&] { load_world(dir / "env", {}); });
    EXPECT_TRUE(has(message, file)) << message;
    EXPECT_TRUE(has(message, what)) << message;
    write_text(dir / "env" / file, keep);
  };
  refused("line_walls.csv", "x0_m,y0_m,x1_m,y1_m\n0,0,1,abc\n", "line_walls.csv:2");
  refused("line_walls.csv", "x0_m,y0_m,x1_m,y1_m\n0,0,1\n", "expected 4 numbers");
  refused("line_walls.csv", "x0_m,y0_m,x1_m,y1_m\n0,0,1,1\n", "neither horizontal nor vertical");
  refused("line_walls.csv", "x0_m,y0_m,x1_m,y1_m\n", "holds no wall segments");
  refused("spawns.json", "{\"spawns\": [{\"x\": 1}]}", "not a spawn list");
  refused("spawns.json", "{\"spawns\": []}", "holds no spawns");
  refused("spawns.json", "{\"spawns\": [", "spawns.json");
  // --walls lines on an environment without line walls says what is missing.
  fs::remove(dir / "env" / "line_walls.csv");
  WorldOptions lines;
  lines.walls = "lines";
  EXPECT_TRUE(has(error_of([&] { load_world(dir / "env", lines); }), "line_walls.csv: missing"));
}

// AutoGDM's rand_env_1 from ../shared (public data without a license, so not in the repository):
// the import, and the paper's controller on it under the paper's rules, against the original
// code's 30 runs (90 % success [77, 100], 0.23 crashed agents per run).
TEST(SwarmulatorImport, RandEnv1MatchesTheOriginalCodesRuns) {
  fs::path anchor =
      fs::path(AUTOGDM_SOURCE_DIR) / ".." / "shared" / "anchors" / "autogdm-rand_env_1";
  if (!fs::exists(anchor / "walls.txt"))
    GTEST_SKIP() << anchor << " is absent: the comparison with the paper's code needs ../shared";
  TempDir dir;
  ImportReport r = import_swarmulator(anchor, dir / "rand_env_1", false);
  EXPECT_EQ(r.frames, 69);
  EXPECT_EQ(r.spawns, 10);
  EXPECT_TRUE(r.wind);
  World world = load_world(dir / "rand_env_1", {});
  EXPECT_NEAR(world.source.x, -5 + 1.1429, 1e-3);
  EXPECT_NEAR(world.source.y, -5 + 6.2143, 1e-3);
  OptionSet o("bench");
  declare_sim_options(o);
  o.set_text("run_length", "68", OptionSource::kCommandLine);
  apply_rules(o);
  SimOptions sim = sim_options(o);
  const BuiltinController* b = find_builtin("sniffy-bug");
  Params p(b->params);
  for (const auto& [name, value] : b->presets.at("evolved")) p.set(name, value);
  int success = 0, crashes = 0;
  double distance = 0, time = 0;
  const int runs = 120;
  for (int k = 0; k < runs; ++k) {
    std::unique_ptr<Controller> c = b->make(p);
    RunResult run = simulate(world, sim, *c, spawns_for(world, sim, uint64_t(k) + 1), k + 100);
    success += run.success;
    crashes += run.collisions;
    distance += run.avg_distance / runs;
    time += run.agents_time_to_source / runs;
  }
  EXPECT_GE(100.0 * success / runs, 77) << success << " of " << runs;
  EXPECT_LE(double(crashes) / runs, 0.45) << crashes << " crashed agents in " << runs << " runs";
  // And how it gets there (docs/benchmark.md: the original's means with our run-to-run spread):
  // average distance to the source 3.13 m (~[2.67, 3.59]), agents' time to the source 47.9 s
  // (~[37.7, 58.1]), over 120 runs as in the docs (60 gave 60.4 s, outside: the time is the
  // noisiest of the three). surge-cast reaches 78 % here but at 5.3 m and 74 s: it fails these.
  EXPECT_GE(distance, 2.67);
  EXPECT_LE(distance, 3.59);
  EXPECT_GE(time, 37.7);
  EXPECT_LE(time, 58.1);
  std::cerr << "rand_env_1, " << runs << " runs: success " << 100.0 * success / runs << " %, "
            << double(crashes) / runs << " crashed agents per run, distance " << distance
            << " m, time to source " << time << " s\n";
}

}  // namespace
}  // namespace autogdm
