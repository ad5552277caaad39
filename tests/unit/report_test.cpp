// The report's scoring rules (issue 29 item 3): every run counts, a failed one as a miss.
#include "report/report.hpp"

#include <gtest/gtest.h>

#include "bench_runner.hpp"
#include "controller_spec.hpp"
#include "sim/simulator.hpp"
#include "sim/synthetic_environment.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

// A controller that flies as `inner` does and, in its last step, fails the run when told to: an
// oracle of which runs are lost, as the best a gaming controller could do.
class GiveUpAtTheEnd : public Controller {
 public:
  GiveUpAtTheEnd(std::unique_ptr<Controller> inner, bool give_up)
      : inner_(std::move(inner)), give_up_(give_up) {}
  void begin(const RunInfo& info) override {
    info_ = info;
    inner_->begin(info);
  }
  void step(std::span<const Observation> obs, std::span<Command> commands) override {
    if (give_up_ && !obs.empty() && obs[0].t + 1.5 * info_.dt >= info_.run_length)
      throw ControllerFailure("gave up: this run looks lost");
    inner_->step(obs, commands);
  }

 private:
  std::unique_ptr<Controller> inner_;
  bool give_up_;
  RunInfo info_;
};

// The synthetic room (a wall with a door) as bench loads it.
World synthetic_room(const test::TempDir& dir) {
  write_synthetic_environment(dir.path() / "room", {});
  return load_world(dir.path() / "room", {});
}

TEST(Report, AControllerThatFailsItsLostRunsRanksNoHigherThanCompletingThem) {
  test::TempDir dir;
  World world = synthetic_room(dir);
  SimOptions sim;
  sim.run_length = 20;
  sim.never_time = 0;
  BenchResults results;
  results.repeats = 24;
  results.controllers = {parse_controller_spec("honest=sniffy-bug:evolved"),
                         parse_controller_spec("gamer=sniffy-bug:evolved")};
  results.runs.assign(2, {});
  int lost = 0;
  for (int r = 0; r < results.repeats; ++r) {
    std::vector<Spawn> spawns = spawns_for(world, sim, 100 + uint64_t(r));
    auto honest_controller = results.controllers[0].make(RunContext{});
    RunResult honest = simulate(world, sim, *honest_controller, spawns, 7 + uint64_t(r));
    GiveUpAtTheEnd gamer_controller(results.controllers[1].make(RunContext{}), !honest.success);
    RunResult gamer = simulate(world, sim, gamer_controller, spawns, 7 + uint64_t(r));
    if (!gamer.ok) score_failed_run(gamer, world, sim, spawns);
    lost += !honest.success;
    EXPECT_EQ(gamer.ok, honest.success);
    results.runs[0].push_back(honest);
    results.runs[1].push_back(gamer);
  }
  ASSERT_GT(lost, 0);
  ASSERT_LT(lost, results.repeats);  // (else there is nothing to gain by failing)
  Summary s = summarize(results, 200, 1);
  const ControllerSummary &honest = s.controllers[0], &gamer = s.controllers[1];
  EXPECT_EQ(gamer.counted, results.repeats);
  EXPECT_EQ(gamer.completed, results.repeats - lost);
  EXPECT_EQ(gamer.failures.size(), size_t(lost));
  // Success: the same (the lost runs are misses either way), never higher; a scoring that left
  // failed runs out would have given the gamer 100 %.
  EXPECT_DOUBLE_EQ(gamer.metrics[0].mean, honest.metrics[0].mean);
  EXPECT_LT(gamer.metrics[0].mean, 100.0);
  // Time to source: a failed run's agents never arrived, as in the honest lost runs.
  EXPECT_DOUBLE_EQ(gamer.metrics[2].mean, honest.metrics[2].mean);
  // Distance: held where they were for the last step instead of flying it; within a step's
  // worth of the honest runs.
  EXPECT_NEAR(gamer.metrics[1].mean, honest.metrics[1].mean, 0.5 * 0.1 / 20 * 2);
  // The paired comparisons use every pair.
  for (const Comparison& c : s.comparisons) EXPECT_EQ(c.pairs, results.repeats) << c.metric;
}

TEST(Report, ARunThatFailsBeforeItsFirstStepScoresItsSpawnDistance) {
  test::TempDir dir;
  World world = synthetic_room(dir);
  SimOptions sim;
  sim.run_length = 30;
  sim.never_time = 100;
  std::vector<Spawn> spawns = spawns_for(world, sim, 5);
  RunResult r;
  r.ok = false;
  r.failure = "create() failed";
  score_failed_run(r, world, sim, spawns);
  double expected = 0;
  for (const Spawn& s : spawns) expected += norm(s.position - world.source) / double(spawns.size());
  EXPECT_DOUBLE_EQ(r.avg_distance, expected);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.agents_time_to_source, 100);
  EXPECT_EQ(r.time_to_source, 30);
  EXPECT_EQ(r.path_efficiency, 0);
}

}  // namespace
}  // namespace autogdm
