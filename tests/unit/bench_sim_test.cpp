// The swarm simulator: walls, lasers, gas readings, spawns, crashes, metrics, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "autogdm/formats/field_sampler.hpp"
#include "autogdm/pipeline/random.hpp"
#include "bench_runner.hpp"
#include "constant_controller.hpp"
#include "controller_spec.hpp"
#include "controllers/builtin.hpp"
#include "report/statistics.hpp"
#include "sim/simulator.hpp"
#include "sim/synthetic_environment.hpp"
#include "sim/wall_map.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::TempDir;

// A random occupancy with a solid border: boxes and single cells.
std::vector<uint8_t> random_solid(int nx, int ny, uint64_t seed) {
  Rng rng(seed);
  std::vector<uint8_t> solid(size_t(nx) * ny, 0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (i == 0 || j == 0 || i == nx - 1 || j == ny - 1 || rng.uniform() < 0.03)
        solid[size_t(j) * nx + i] = 1;
  for (int b = 0; b < 8; ++b) {
    int i0 = int(rng.uniform_int(0, nx - 10)), j0 = int(rng.uniform_int(0, ny - 10));
    int w = int(rng.uniform_int(1, 9)), h = int(rng.uniform_int(1, 9));
    for (int j = j0; j < j0 + h; ++j)
      for (int i = i0; i < i0 + w; ++i) solid[size_t(j) * nx + i] = 1;
  }
  return solid;
}

TEST(WallMap, RaysMatchTestingEverySegment) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    int nx = 97, ny = 83;
    std::vector<uint8_t> solid = random_solid(nx, ny, seed);
    WallMap walls(solid, nx, ny, 0.1, {-1.0, 2.0});
    Rng rng(seed * 7);
    int tested = 0;
    while (tested < 4000) {
      int i = int(rng.uniform_int(0, nx - 1)), j = int(rng.uniform_int(0, ny - 1));
      if (solid[size_t(j) * nx + i]) continue;
      Vec2 p{-1.0 + (i + rng.uniform()) * 0.1, 2.0 + (j + rng.uniform()) * 0.1};
      double a = rng.uniform(0, 2 * M_PI);
      // Axis-aligned rays too: constant-yaw agents with heading 0 fly those.
      if (tested % 4 == 0) a = (tested / 4 % 4) * M_PI / 2;
      Vec2 d{std::cos(a), std::sin(a)};
      if (tested % 4 == 0) d = laser_direction(tested / 4 % 4);
      double range = rng.uniform(0.5, 12);
      ASSERT_NEAR(walls.ray(p, d, range), walls.ray_brute_force(p, d, range), 1e-9)
          << "seed " << seed << " from (" << p.x << ", " << p.y << ") angle " << a;
      ++tested;
    }
  }
}

TEST(WallMap, SegmentsAreMergedCellEdges) {
  // A 4 x 3 free room inside a solid ring: 4 merged segments, nothing else.
  int nx = 6, ny = 5;
  std::vector<uint8_t> solid(size_t(nx) * ny, 1);
  for (int j = 1; j <= 3; ++j)
    for (int i = 1; i <= 4; ++i) solid[size_t(j) * nx + i] = 0;
  WallMap walls(solid, nx, ny, 0.5, {0, 0});
  ASSERT_EQ(walls.segments().size(), 4u);
  // From the room's centre the lasers see the walls at the exact distances.
  Vec2 centre{1.5, 1.25};
  EXPECT_NEAR(walls.ray(centre, {1, 0}, 10), 1.0, 1e-12);
  EXPECT_NEAR(walls.ray(centre, {-1, 0}, 10), 1.0, 1e-12);
  EXPECT_NEAR(walls.ray(centre, {0, 1}, 10), 0.75, 1e-12);
  EXPECT_NEAR(walls.ray(centre, {0, -1}, 10), 0.75, 1e-12);
  EXPECT_NEAR(walls.ray(centre, {1, 0}, 0.4), 0.4, 1e-12);  // out of range
  double diagonal = walls.ray(centre, with_length({1, 1}, 1), 10);
  EXPECT_NEAR(diagonal, std::sqrt(2.0) * 0.75, 1e-12);
  EXPECT_NEAR(walls.first_hit({1.5, 1.25}, {1.5, 2.25}), 0.75, 1e-12);
  EXPECT_LT(walls.first_hit({1.5, 1.25}, {1.6, 1.35}), 0);
}

class SyntheticWorld : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    write_synthetic_environment(dir_->path() / "room", {});
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::filesystem::path room() { return dir_->path() / "room"; }
  static TempDir* dir_;
};
TempDir* SyntheticWorld::dir_ = nullptr;

TEST_F(SyntheticWorld, GasReadingsAreTheSamplersValues) {
  World w = load_world(room(), {});
  EXPECT_DOUBLE_EQ(w.flight_height, 0.5);  // the source's height
  auto file = std::make_shared<FieldFile>(room() / "gas.h5");
  FieldSampler sampler(file);
  Rng rng(3);
  for (int k = 0; k < 500; ++k) {
    double x = rng.uniform(0, 10), y = rng.uniform(0, 10), t = rng.uniform(0, 12);
    EXPECT_NEAR(w.gas.at_time(t, false, x, y), sampler.value(x, y, 0.5, t, TimeMode::kHold), 1e-4);
    EXPECT_NEAR(w.gas.at_time(t, true, x, y), sampler.value(x, y, 0.5, t, TimeMode::kLinear), 1e-4);
  }
  ASSERT_FALSE(w.wind.empty());
  EXPECT_NEAR(w.wind.at_time(0, false, 3, 3, 0), 0.5, 1e-6);
}

TEST_F(SyntheticWorld, ShortestPathGoesThroughTheDoor) {
  World w = load_world(room(), {});
  // Straight from the far side of the wall the path must go round through the door at
  // y = 5.5 .. 6.7 (x = 5 .. 5.1): longer than the straight line, shorter than a detour twice as
  // far.
  Vec2 p{8, 2};
  double straight = norm(p - w.source);
  double via_door = norm(Vec2{5.05, 5.6} - w.source) + norm(p - Vec2{5.05, 5.6});
  double path = w.shortest_path(p);
  EXPECT_GT(path, straight + 0.5);
  EXPECT_NEAR(path, via_door, 0.08 * via_door);  // 8-connected grid paths overestimate by < 8 %
  EXPECT_LT(w.shortest_path({-5, 0}), 0);
}

TEST_F(SyntheticWorld, SpawnsFollowTheProtocol) {
  World w = load_world(room(), {});
  SimOptions o;
  for (int r = 0; r < 200; ++r) {
    std::vector<Spawn> s = draw_spawns(w, o, spawn_seed(1, w.name, r));
    ASSERT_EQ(s.size(), 3u);
    for (size_t a = 0; a < s.size(); ++a) {
      EXPECT_TRUE(w.in_region(s[a].position));
      EXPECT_GE(norm(s[a].position - w.source), o.spawn_min_source);
      for (int k = 0; k < 4; ++k)
        EXPECT_GE(w.walls.ray(s[a].position, laser_direction(k), 10), o.spawn_clearance - 1e-9);
      double nearest = 1e9;
      for (size_t b = 0; b < s.size(); ++b)
        if (b != a) nearest = std::min(nearest, norm(s[a].position - s[b].position));
      EXPECT_GE(nearest, o.spawn_min_gap);
      EXPECT_LE(nearest, o.spawn_max_gap);
    }
  }
  // Same seed, same spawns; another repeat, others.
  EXPECT_EQ(draw_spawns(w, o, 5)[0].position, draw_spawns(w, o, 5)[0].position);
  EXPECT_NE(draw_spawns(w, o, 5)[0].position, draw_spawns(w, o, 6)[0].position);
}

TEST_F(SyntheticWorld, SpawningWhereThereIsNoRoomIsAClearError) {
  World w = load_world(room(), {});
  SimOptions o;
  o.spawn_min_source = 50;
  EXPECT_NE(test::error_of([&] { draw_spawns(w, o, 1); }).find("no room to spawn 3 agents"),
            std::string::npos);
}

using test::Constant;

TEST_F(SyntheticWorld, AnAgentFlyingIntoAWallCrashesAndStops) {
  World w = load_world(room(), {});
  SimOptions o;
  o.run_length = 30;
  o.track_every = 0.1;
  // Heading 90 degrees: body +x is world +y, so flying body +x goes north to the wall at y = 9.9.
  std::vector<Spawn> spawns = {{{3, 7}, M_PI / 2}};
  Constant c({0.5, 0});
  RunResult r = simulate(w, o, c, spawns, 1);
  ASSERT_TRUE(r.ok);
  const AgentResult& a = r.agents[0];
  EXPECT_TRUE(a.crashed);
  EXPECT_EQ(a.crash_reason, "laser");
  // It stops within a step of where its laser would read 0.1 m: 2.8 m at 0.5 m/s after the
  // P controller's lag.
  EXPECT_NEAR(a.crash_time, 2.8 / 0.5 + 0.2, 0.35);
  EXPECT_GT(a.track.back().y, 9.7);
  EXPECT_LT(a.track.back().y, 9.9);
  EXPECT_EQ(r.collisions, 1);
  // The observations are in the body frame: odometry grows along body +x, laser 0 shrinks.
  const Observation& late = c.seen[40];
  EXPECT_NEAR(late.position.y, 0, 1e-9);
  EXPECT_GT(late.position.x, 1.5);
  EXPECT_NEAR(late.laser[0], 9.9 - 7 - late.position.x, 1e-9);
  EXPECT_NEAR(late.wind.y, -0.5, 1e-6);  // world +x wind is body -y at heading 90 degrees
  EXPECT_FALSE(c.seen[0].neighbours.size());
}

// What every controller kind is given as gas is the agent's sensor: the mox model over the very
// concentrations the ideal sensor reports, step by step, its neighbours' readings included.
TEST_F(SyntheticWorld, ControllersSeeTheSensorModelsReadings) {
  World w = load_world(room(), {});
  SimOptions o;
  o.run_length = 10;
  o.gas_update = 0;
  std::vector<Spawn> spawns = {{{2, 5}, 0}, {{2.8, 5.6}, 0}};
  Constant ideal({0.2, 0});
  ASSERT_TRUE(simulate(w, o, ideal, spawns, 1).ok);
  o.gas_sensor.model = "mox";
  o.gas_sensor.mox_noise = 0;
  o.anemometer.noise = 0.05;
  Constant mox({0.2, 0});
  ASSERT_TRUE(simulate(w, o, mox, spawns, 1).ok);
  ASSERT_EQ(ideal.seen.size(), mox.seen.size());
  GasSensor model(o.gas_sensor, 99);
  double peak = 0;
  int wind_differs = 0, neighbour_checks = 0;
  for (size_t n = 0; n < ideal.seen.size(); n += 2) {  // agent 0 of each step
    double expected = model.step(ideal.seen[n].gas, ideal.seen[n].t, o.dt);
    EXPECT_DOUBLE_EQ(mox.seen[n].gas, expected) << "step " << n / 2;
    if (!mox.seen[n + 1].neighbours.empty()) {
      EXPECT_DOUBLE_EQ(mox.seen[n + 1].neighbours[0].gas, mox.seen[n].gas);
      ++neighbour_checks;
    }
    peak = std::max(peak, mox.seen[n].gas);
    wind_differs += mox.seen[n].wind.x != ideal.seen[n].wind.x;
  }
  EXPECT_GT(peak, 0);           // the agents flew through gas
  EXPECT_GT(wind_differs, 50);  // and felt a noisy anemometer
  EXPECT_GT(neighbour_checks, 50);
}

TEST_F(SyntheticWorld, TwoAgentsCloserThanHalfAMetreBothCrash) {
  World w = load_world(room(), {});
  SimOptions o;
  o.run_length = 10;
  std::vector<Spawn> spawns = {{{2, 2}, 0}, {{3.5, 2}, M_PI}};  // facing each other
  Constant c({0.5, 0});
  RunResult r = simulate(w, o, c, spawns, 1);
  EXPECT_EQ(r.collisions, 2);
  EXPECT_EQ(r.agents[0].crash_reason, "agent 1");
  EXPECT_NEAR(r.agents[0].crash_time, 1.0 / 1.0 + 0.2, 0.25);  // closing at 1 m/s from 1.5 m
  // Each saw the other in its own frame, 1.5 m ahead at the start.
  ASSERT_EQ(c.seen[0].neighbours.size(), 1u);
  EXPECT_NEAR(c.seen[0].neighbours[0].position.x, 1.5, 1e-9);
  EXPECT_NEAR(c.seen[1].neighbours[0].position.x, 1.5, 1e-9);
}

TEST_F(SyntheticWorld, MetricsOfAStraightFlightToTheSource) {
  World w = load_world(room(), {});
  SimOptions o;
  o.run_length = 20;
  o.velocity_gain = 1e9;  // no lag: the path is exactly the straight line
  // 3.3 m east of the source (west of the wall), flying west (body +x at heading 180 degrees).
  std::vector<Spawn> spawns = {{{w.source.x + 3.3, w.source.y}, M_PI}};
  Constant c({0.5, 0});
  RunResult r = simulate(w, o, c, spawns, 1);
  ASSERT_TRUE(r.success);
  // It reaches 1.5 m from the source after 1.8 m: 3.6 s.
  EXPECT_NEAR(r.time_to_source, 3.6, 0.1 + 1e-9);
  EXPECT_NEAR(r.agents[0].path_to_reach, 1.8, 0.05 + 1e-9);
  EXPECT_NEAR(r.agents[0].shortest_path, 1.8, 0.1);
  EXPECT_NEAR(r.path_efficiency, 1.0, 0.05);
  // It crashes into the west wall at x = 0.1 (laser 0.1 m); mean distance of the samples.
  EXPECT_TRUE(r.agents[0].crashed);
  double expected = 0;
  long steps = std::lround(o.run_length / o.dt);
  double x = w.source.x + 3.3;
  for (long k = 1; k <= steps; ++k) {
    if (x - 0.1 >= 0.1) x -= 0.05;  // it stops at the first position where its laser reads < 0.1
    expected += std::abs(x - w.source.x);
  }
  EXPECT_NEAR(r.avg_distance, expected / steps, 1e-6);
}

// surge-map remembers what its lasers hit: a wall cell seen straight ahead from one place still
// turns it back from a place where the laser misses that cell (a corner passing 0.08 m by).
TEST(SurgeMap, RemembersWallsItsLasersNoLongerSee) {
  const BuiltinController* spec = find_builtin("surge-map");
  ASSERT_NE(spec, nullptr);
  RunInfo info;
  info.agents = 1;
  info.speed = 0.5;
  info.laser_range = 20;
  info.has_wind = true;
  auto observe = [](Vec2 position, double ahead) {
    Observation ob;
    ob.position = position;
    ob.laser = {ahead, 20, 20, 20};
    ob.gas = 50;  // above the threshold: it surges upwind, which is +x
    ob.has_wind = true;
    ob.wind = {-1, 0};
    return ob;
  };
  Observation seen = observe({0, 0}, 1.0);           // the wall cell at x = 1, y = 0
  Observation passing = observe({0.85, -0.08}, 20);  // its laser passes below that cell
  Command command[1];
  std::unique_ptr<Controller> fresh = spec->make(Params(spec->params));
  fresh->begin(info);
  fresh->step({&passing, 1}, command);
  EXPECT_GT(command[0].velocity.x, 0.4);  // nothing seen: straight on upwind
  std::unique_ptr<Controller> mapper = spec->make(Params(spec->params));
  mapper->begin(info);
  mapper->step({&seen, 1}, command);
  mapper->step({&passing, 1}, command);
  EXPECT_LT(command[0].velocity.x, 0);  // the remembered cell 0.15 m ahead pushes it back
  Params no_band(spec->params);
  no_band.set("band", 0);  // only cells on the axis itself: the cell is 0.08 m off it
  std::unique_ptr<Controller> narrow = spec->make(no_band);
  narrow->begin(info);
  narrow->step({&seen, 1}, command);
  narrow->step({&passing, 1}, command);
  EXPECT_GT(command[0].velocity.x, 0.4);
}

// Without gas to follow, surge-map's exploration covers more of the room than surge-cast's random
// walk (distinct 1 m cells visited by the swarm, over ten seeds).
TEST(SurgeMap, ExploresMoreOfTheRoomThanARandomWalk) {
  TempDir dir;
  SyntheticEnvironment open;
  open.wall = false;
  open.width = open.height = 20;
  write_synthetic_environment(dir.path() / "open", open);
  World w = load_world(dir.path() / "open", {});
  SimOptions o;
  o.agents = 2;
  o.run_length = 200;
  o.track_every = 0.5;
  auto coverage = [&](const std::string& name) {
    const BuiltinController* spec = find_builtin(name);
    Params p(spec->params);
    p.set("threshold", 1e6);  // never detects: exploration only
    double cells = 0;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      std::unique_ptr<Controller> c = spec->make(p);
      RunResult r = simulate(w, o, *c, draw_spawns(w, o, seed), seed);
      EXPECT_TRUE(r.ok);
      std::set<std::pair<long, long>> visited;
      for (const AgentResult& a : r.agents)
        for (Vec2 q : a.track) visited.insert({long(std::floor(q.x)), long(std::floor(q.y))});
      cells += double(visited.size());
    }
    return cells / 10;
  };
  double mapped = coverage("surge-map"), random = coverage("surge-cast");
  EXPECT_GT(mapped, 1.1 * random) << "surge-map " << mapped << " cells, surge-cast " << random;
}

TEST(Statistics, BootstrapIntervalsAndPairedPValues) {
  std::vector<double> values;
  Rng rng(1);
  for (int k = 0; k < 400; ++k) values.push_back(rng.uniform() < 0.3 ? 1 : 0);
  Estimate e = bootstrap_mean(values, 5000, 7);
  double se = std::sqrt(e.mean * (1 - e.mean) / 400);
  EXPECT_NEAR(e.low, e.mean - 1.96 * se, 0.01);
  EXPECT_NEAR(e.high, e.mean + 1.96 * se, 0.01);
  // Clearly different pairs: tiny p; the same data twice: p = 1; noise only: large p.
  std::vector<double> a, b, c;
  for (int k = 0; k < 100; ++k) {
    a.push_back(rng.uniform());
    b.push_back(a.back() + 0.3 + 0.1 * rng.uniform());
    c.push_back(a.back() + 0.1 * (rng.uniform() - 0.5));
  }
  EXPECT_LT(paired_bootstrap_p(a, b, 5000, 1), 0.001);
  EXPECT_EQ(paired_bootstrap_p(a, a, 5000, 1), 1.0);
  EXPECT_GT(paired_bootstrap_p(a, c, 5000, 1), 0.05);
}

}  // namespace
}  // namespace autogdm
