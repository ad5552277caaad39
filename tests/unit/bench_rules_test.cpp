// The world rule sets (swarmulator, autogdm-1), line walls, and Sniffy Bug as the paper's code
// runs it, each against a case computed by hand from the code's logic.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "autogdm/formats/field_file.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "constant_controller.hpp"
#include "controllers/builtin.hpp"
#include "sim/sim_options.hpp"
#include "sim/simulator.hpp"
#include "sim/synthetic_environment.hpp"
#include "sim/wall_map.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::TempDir;

SimOptions rules(const std::string& name,
                 const std::vector<std::pair<std::string, std::string>>& extra = {}) {
  OptionSet o("bench");
  declare_sim_options(o);
  o.set_text("rules", name, OptionSource::kCommandLine);
  for (const auto& [k, v] : extra) o.set_text(k, v, OptionSource::kCommandLine);
  apply_rules(o);
  world_options(o);  // checks --walls
  return sim_options(o);
}

TEST(Rules, EachSetGivesItsValuesAndExplicitOptionsWin) {
  SimOptions s = rules("swarmulator");
  EXPECT_TRUE(s.particle_dynamics);
  EXPECT_DOUBLE_EQ(s.velocity_gain, 1);
  EXPECT_TRUE(s.crash_before_move);
  EXPECT_DOUBLE_EQ(s.crash_laser, 0.1);
  EXPECT_DOUBLE_EQ(s.crash_agents, 0.5);
  EXPECT_TRUE(s.gas_cell_lookup);
  EXPECT_DOUBLE_EQ(s.gas_quantum, 0.001);
  EXPECT_DOUBLE_EQ(s.gas_update, 0);
  EXPECT_DOUBLE_EQ(s.laser_range, 0);
  EXPECT_TRUE(s.crashed_visible);
  EXPECT_TRUE(s.clock_after_first);
  EXPECT_DOUBLE_EQ(s.never_time, 100);
  EXPECT_GT(s.spawn_min_gap, s.crash_agents);
  SimOptions old = rules("autogdm-1");
  EXPECT_FALSE(old.particle_dynamics);
  EXPECT_DOUBLE_EQ(old.velocity_gain, 5);
  EXPECT_FALSE(old.crash_before_move);
  EXPECT_FALSE(old.gas_cell_lookup);
  EXPECT_DOUBLE_EQ(old.gas_update, 1);
  EXPECT_DOUBLE_EQ(old.laser_range, 4);
  EXPECT_FALSE(old.crashed_visible);
  EXPECT_EQ(rules("swarmulator", {{"velocity_gain", "3"}}).velocity_gain, 3);
  EXPECT_NE(test::error_of([] { rules("swarmulatr"); }).find("swarmulator"), std::string::npos);
  for (const char* option :
       {"dynamics", "crash_check", "crashed_agents", "gas_sampling", "clock", "spawns", "walls"}) {
    std::string message = test::error_of([&] { rules("swarmulator", {{option, "sometimes"}}); });
    std::string dashed = option;
    std::replace(dashed.begin(), dashed.end(), '_', '-');
    EXPECT_NE(message.find("--" + dashed + " must be one of"), std::string::npos) << message;
  }
  EXPECT_NE(test::error_of([] {
              rules("swarmulator", {{"spawn_min_gap", "0.5"}});
            }).find("could start crashed"),
            std::string::npos);
}

using test::Constant;

class RulesWorld : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    write_synthetic_environment(dir_->path() / "room", {});
  }
  static void TearDownTestSuite() { delete dir_; }
  static World world() { return load_world(dir_->path() / "room", {}); }
  static std::filesystem::path room() { return dir_->path() / "room"; }
  static TempDir* dir_;
};
TempDir* RulesWorld::dir_ = nullptr;

TEST_F(RulesWorld, ParticleDynamicsSaturatePerAxisAndIntegrateTheAcceleration) {
  World w = world();
  SimOptions o = rules("swarmulator", {{"run_length", "0.2"}});
  o.track_every = 0.1;
  Constant c({1, 1});  // both components over 0.5: each saturates on its own
  RunResult r = simulate(w, o, c, {{{3, 3}, 0}}, 1);
  // Step 1: a = 1 * (0.5 - 0) = 0.5, v = 0.05, x += 0.05 * 0.1 + 0.5 * 0.5 * 0.01 = 0.0075.
  // Step 2: a = 0.45, v = 0.095, x += 0.0095 + 0.5 * 0.45 * 0.01 = 0.01175.
  ASSERT_EQ(r.agents[0].track.size(), 3u);
  EXPECT_NEAR(r.agents[0].track[1].x, 3.0075, 1e-12);
  EXPECT_NEAR(r.agents[0].track.back().x, 3.01925, 1e-12);
  EXPECT_NEAR(r.agents[0].track.back().y, 3.01925, 1e-12);
}

TEST_F(RulesWorld, OneCellWallsAreReadFromTheirCentreLine) {
  World w = world();
  // Facing east at (3, 5): the wall cells x = 5.0 .. 5.1 (no door at y = 5).
  for (auto [offset, expected] : {std::pair{"-1", 2.05}, std::pair{"0", 2.0}}) {
    SimOptions o = rules("swarmulator", {{"run_length", "0.1"}, {"laser_offset", offset}});
    Constant c({0, 0});
    simulate(w, o, c, {{{3, 5}, 0}}, 1);
    EXPECT_NEAR(c.seen[0].laser[0], expected, 1e-9) << offset;
  }
}

TEST_F(RulesWorld, GasIsTheHeldFrameOfTheAgentsCellTruncatedToThousandths) {
  World w = world();
  SimOptions o = rules("swarmulator", {{"run_length", "2"}});
  Constant c({0, 0});
  Vec2 p{2.34, 5.07};
  simulate(w, o, c, {{p, 0}}, 1);
  FieldFile gas(room() / "gas.h5");
  const Grid3& g = gas.meta().grid;
  int i = int(std::floor((p.x - g.origin[0]) / g.cell)),
      j = int(std::floor((p.y - g.origin[1]) / g.cell));
  int k = int(std::floor((0.5 - g.origin[2]) / g.cell));
  for (int step : {0, 9, 10, 15}) {  // frames 0, 0, 1, 1
    size_t frame = size_t(step / 10);
    double v = gas.read_frame(frame)[g.index(i, j, k)];
    EXPECT_NEAR(c.seen[size_t(step)].gas, std::floor(v * 1000 + 1e-6) / 1000, 1e-9) << step;
    EXPECT_GT(c.seen[size_t(step)].gas, 0);
  }
}

TEST_F(RulesWorld, TheClockTicksAfterAgentZeroAndCrashedAgentsStayInTheWay) {
  World w = world();
  SimOptions o = rules("swarmulator", {{"run_length", "12"}});
  // Agent 0 flies west into agent 1, which stands still: both crash ("agent"), and agent 2 then
  // flies into the crashed pair (still an obstacle under the swarmulator rules).
  std::vector<Spawn> spawns = {{{3, 3}, M_PI}, {{2, 3}, 0}, {{4, 3}, M_PI}};
  class Some : public Controller {
   public:
    void begin(const RunInfo&) override {}
    void step(std::span<const Observation> obs, std::span<Command> out) override {
      for (size_t a = 0; a < obs.size(); ++a) {
        times.push_back(obs[a].t);
        neighbours.push_back(obs[a].neighbours.size());
        out[a].velocity = a == 1 ? Vec2{} : Vec2{0.5, 0};
      }
    }
    std::vector<double> times;
    std::vector<size_t> neighbours;
  } c;
  RunResult r = simulate(w, o, c, spawns, 1);
  EXPECT_DOUBLE_EQ(c.times[0], 0.0);
  EXPECT_DOUBLE_EQ(c.times[1], 0.1);  // agent 1 sees the tick after agent 0's step
  EXPECT_DOUBLE_EQ(c.times[2], 0.1);
  EXPECT_EQ(r.collisions, 3);
  EXPECT_EQ(r.agents[2].crash_reason.rfind("agent", 0), 0u);
  EXPECT_EQ(c.neighbours.back(), 2u);  // the crashed agents are still reported
  // Under autogdm-1 the crashed pair drops out and agent 2 flies on until the wall.
  SimOptions old = rules("autogdm-1", {{"run_length", "12"}});
  RunResult r1 = simulate(w, old, c, spawns, 1);
  EXPECT_EQ(r1.agents[2].crash_reason, "laser");
}

TEST_F(RulesWorld, TimeToSourceIsTheAgentsMeanWithNeverTimeAndTheLeastDistanceIsKept) {
  World w = world();
  SimOptions o = rules(
      "swarmulator", {{"run_length", "20"}, {"dynamics", "point-mass"}, {"velocity_gain", "1e9"}});
  // Agent 0 flies west from 3.3 m east of the source: within 1.5 m after 1.8 m, at 3.6 s (it
  // then reaches x = 0.2 and stops). Agent 1 stays 4 m north-east of it and never arrives.
  std::vector<Spawn> spawns = {{{w.source.x + 3.3, w.source.y}, M_PI},
                               {{w.source.x + 3.0, w.source.y + 2.5}, 0}};
  class Split : public Controller {
   public:
    void begin(const RunInfo&) override {}
    void step(std::span<const Observation> obs, std::span<Command> out) override {
      out[0].velocity = {0.5, 0};
      (void)obs;
    }
  } c;
  RunResult r = simulate(w, o, c, spawns, 1);
  EXPECT_NEAR(r.time_to_source, 3.6, 0.1 + 1e-9);
  EXPECT_NEAR(r.agents_time_to_source, (r.time_to_source + 100) / 2, 1e-9);
  EXPECT_LT(r.agents[0].min_distance, 0.06);  // it flies over the source
  EXPECT_NEAR(r.agents[1].min_distance, norm(spawns[1].position - w.source), 1e-9);
  o.never_time = 0;  // the run length instead
  EXPECT_NEAR(simulate(w, o, c, spawns, 1).agents_time_to_source, (r.time_to_source + 20) / 2,
              1e-9);
}

TEST(LineWalls, RaysSeeSegmentsWithSwarmulatorsMargin) {
  WallMap walls(std::vector<WallSegment>{{{0, 1}, {1, 1}}, {{3, 0}, {3, 2}}}, kSwarmulatorMargin);
  EXPECT_NEAR(walls.ray({0.5, 0}, {0, 1}, 14), 1.0, 1e-12);
  EXPECT_NEAR(walls.ray({1.04, 0}, {0, 1}, 14), 1.0, 1e-12);     // 4 cm past the end still hits
  EXPECT_NEAR(walls.ray({1.06, 0}, {0, 1}, 14), 14, 1e-12);      // 6 cm past it does not
  EXPECT_NEAR(walls.ray({0.5, 1.03}, {0, 1}, 14), 0.03, 1e-12);  // 3 cm behind the sensor
  EXPECT_NEAR(walls.ray({0.5, 1.5}, {1, 0}, 14), 2.5, 1e-12);
  EXPECT_NEAR(walls.ray({-1, 1}, {1, 0}, 14), 4.0, 1e-12);  // parallel lines never meet
  EXPECT_GT(walls.first_hit({0.5, 0.9}, {0.5, 1.1}), 0);    // moves cross the exact segment
  EXPECT_LT(walls.first_hit({1.04, 0.9}, {1.04, 1.1}), 0);
  EXPECT_NE(test::error_of([] {
              WallMap diagonal(std::vector<WallSegment>{{{0, 0}, {1, 1}}}, kSwarmulatorMargin);
            }).find("neither horizontal nor vertical"),
            std::string::npos);
}

// Sniffy Bug from bug_repulsion.cpp. Agent 0 starts at (0, -3) in the arena facing north (yaw
// 90 degrees: body +x is north, body -y east); agent 1 reports gas 5 ppm 3 m ahead, at the arena's
// centre. The code's lasers are (forward, right, back, left) = autogdm's (0, 3, 2, 1).
struct SniffyCase {
  std::unique_ptr<Controller> controller;
  RunInfo info;
  Observation ob;
  explicit SniffyCase(bool fix_slips) {
    const BuiltinController* b = find_builtin("sniffy-bug");
    Params p(b->params);  // Table I's manual values
    p.set("w", 0);
    p.set("phi_p", 0);
    p.set("phi_g", 1);
    p.set("d_wp", 0.01);
    p.set("fix_slips", fix_slips ? 1 : 0);
    controller = b->make(p);
    info.agents = 2;
    info.starts = {{{0, -3}, M_PI / 2}, {{0, 0}, 0}};
    controller->begin(info);
    ob.agent = 0;
    ob.t = 0.1;
    ob.laser = {4, 4, 4, 4};
    ob.neighbours = {{1, {3, 0}, 5.0}};
  }
  Vec2 step() {
    std::vector<Observation> obs = {ob, Observation{}};
    obs[1].agent = 1;
    obs[1].crashed = true;  // only agent 0 is driven here
    std::vector<Command> out(2);
    controller->step(obs, out);
    ob.t += 0.1;
    return out[0].velocity;
  }
};

TEST(SniffyBugCode, TheSwarmsNewBestGivesAWaypointAndTheCodesLaserChoice) {
  // The goal lies straight ahead (north): get_heading_to_point gives 2 pi, update_direction finds
  // lower laser 0 and compares 2 pi with 0 + orientation 0 unwrapped: off by 2 pi > pi/4, so it
  // follows laser 1, the right one (body -y). With fix_slips the angle is 0: laser 0, forward.
  SniffyCase faithful(false), fixed(true);
  Vec2 v = faithful.step();
  EXPECT_NEAR(v.x, 0, 1e-12);
  EXPECT_NEAR(v.y, -0.5, 1e-12);
  Vec2 f = fixed.step();
  EXPECT_NEAR(f.x, 0.5, 1e-12);
  EXPECT_NEAR(f.y, 0, 1e-12);
}

TEST(SniffyBugCode, WallFollowingStartsOnTheSideTheCodePicks) {
  // Then forward and right read 1 m (< d_laser 1.5): wall following. wall_follow_init compares
  // the body heading 2 pi with world headings |2 pi - 0| = 2 pi and |2 pi - pi/2| = 1.5 pi: start
  // at laser 1 searching left (1, 0, then 3): laser 3, left (body +y). With fix_slips: start at
  // laser 0 searching right (0, 1, then 2): laser 2, back (body -x).
  SniffyCase faithful(false), fixed(true);
  faithful.step();
  fixed.step();
  for (SniffyCase* c : {&faithful, &fixed}) c->ob.laser = {1.0, 4, 4, 1.0};
  Vec2 v = faithful.step();
  EXPECT_NEAR(v.x, 0, 1e-12);
  EXPECT_NEAR(v.y, 0.5, 1e-12);
  Vec2 f = fixed.step();
  EXPECT_NEAR(f.x, -0.5, 1e-12);
  EXPECT_NEAR(f.y, 0, 1e-12);
}

TEST(SniffyBugCode, AnAgentThatMissedTheFirstTickFliesForwardUntilItsFirstWaypoint) {
  // Agents 1.. never see simtime == 0 in the code, so their goal stays at the arena's origin and
  // their line is empty (distance NaN): they follow laser 0 until a waypoint is made.
  const BuiltinController* b = find_builtin("sniffy-bug");
  std::unique_ptr<Controller> c = b->make(Params(b->params));
  RunInfo info;
  info.agents = 2;
  info.starts = {{{-4, -4}, 0}, {{3, 3}, 0.3}};
  c->begin(info);
  std::vector<Observation> obs(2);
  obs[0].crashed = true;
  obs[1].agent = 1;
  obs[1].t = 0.1;
  obs[1].laser = {4, 4, 4, 4};
  std::vector<Command> out(2);
  c->step(obs, out);
  EXPECT_NEAR(out[1].velocity.x, 0.5, 1e-12);
  EXPECT_NEAR(out[1].velocity.y, 0, 1e-12);
}

}  // namespace
}  // namespace autogdm
