#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "controller.hpp"
#include "sim/sensors.hpp"
#include "sim/world.hpp"

namespace autogdm {

// The protocol of one benchmark run. The struct's defaults are the `autogdm-1` world rules (the
// rules of autogdm before the `swarmulator` set); the command line's defaults are `swarmulator`
// (rule_presets() and docs/benchmark.md list both, with their sources).
struct SimOptions {
  std::string rules = "autogdm-1";
  int agents = 3;
  double dt = 0.1;
  double run_length = 100;
  double speed = 0.5;         // V_desired, also the largest speed a command may ask
  double velocity_gain = 5;   // P controller: dv/dt = gain * (command - v), 1/s
  double laser_range = 4;     // metres (the Crazyflie multi-ranger's VL53L1x)
  double crash_laser = 0.1;   // a laser reading below this is a crash
  double crash_agents = 0.5;  // two agents closer than this both crash
  double success_radius = 1.5;
  double gas_update = 1;         // seconds between gas readings' updates (0: every step)
  bool gas_linear = false;       // interpolate in time between frames instead of holding
  double gas_start = 0;          // gas time at the start of the run
  double range_noise = 0;        // standard deviation of relative positions (UWB), metres
  GasSensorSpec gas_sensor;      // ideal: the sampled concentration itself
  AnemometerSpec anemometer;     // ideal: the sampled wind itself
  double spawn_clearance = 0.5;  // least distance from a spawn to a wall
  double spawn_min_source = 3;   // least distance from a spawn to the source
  double spawn_min_gap = 0.5, spawn_max_gap = 1.5;  // between an agent and its nearest neighbour
  double track_every = 0;  // seconds between recorded track points; 0: none
  // World rules that differ between the rule sets.
  bool particle_dynamics =
      false;  // per-axis saturation, a = gain (v_cmd - v), x += v dt + a dt^2/2
  bool crash_before_move = false;  // lasers and agent gaps checked before a move (the agent stays)
  bool gas_cell_lookup = false;    // the value of the cell holding the agent, not bilinear
  double gas_quantum = 0;          // readings truncated to multiples of this, ppm (0: none)
  double laser_offset = 0;         // added to every reading, m; < 0: half a cell on cell walls
  bool crashed_visible = false;    // crashed agents still sense, broadcast and are seen
  bool clock_after_first =
      false;  // agents 1.. see t + dt (Swarmulator's clock ticks after agent 0)
  // Spawns: "random" (draw_spawns), "env" (the environment's spawns.json, the same every
  // repeat) or "auto" (env when it has one).
  std::string spawns = "random";
  // What an agent that never reaches the source counts in the mean time to source, s; <= 0: the
  // run length. The paper's analysis uses first_in_source's initial 100 s.
  double never_time = 0;
};

// The option values of a named world rule set ("swarmulator" or "autogdm-1"), by option name.
const std::vector<std::pair<std::string, std::string>>& rule_preset(const std::string& rules);

// Spawns for one (environment, repeat): in the source's free region, clear of walls, at least
// spawn_min_source from the source, each agent spawn_min_gap .. spawn_max_gap from its nearest
// other agent, random headings. Depends only on the world and the seed, never on the controller.
std::vector<Spawn> draw_spawns(const World& world, const SimOptions& options, uint64_t seed);
// The spawns of one (environment, repeat) as the options say: drawn, or the environment's own.
std::vector<Spawn> spawns_for(const World& world, const SimOptions& options, uint64_t seed);

struct AgentResult {
  Spawn spawn;
  bool reached = false;
  double time_to_source = 0;  // first time within the success radius (run length if never)
  double avg_distance = 0;    // over the run's steps
  bool crashed = false;
  double crash_time = 0;
  std::string crash_reason;    // "wall", "laser", "agent N"
  double path_length = 0;      // travelled over the whole run
  double path_to_reach = 0;    // travelled until first within the success radius
  double shortest_path = 0;    // from the spawn to the success circle along free cells
  double path_efficiency = 0;  // shortest_path / path_to_reach; 0 when never reached
  double min_distance = 0;     // least horizontal distance to the source over the run
  std::vector<Vec2> track;     // world positions every track_every seconds
};

struct RunResult {
  std::string environment;
  int repeat = 0;
  bool ok = true;
  std::string failure;  // why a run did not finish (a plug-in's crash, time-out, bad answer)
  // A failed run still counts (score_failed_run): a miss, the run's distance as if every agent
  // stayed where it was from the failure on. Not counted only when the environment itself could
  // not be loaded (every controller's runs there fail alike).
  bool counted = true;
  bool success = false;
  double time_to_source = 0;         // first arrival of any agent (run length if none)
  double agents_time_to_source = 0;  // mean over agents of their first arrival (never_time if not)
  double avg_distance = 0;
  int collisions = 0;
  double path_efficiency = 0;  // of the first agent to reach the source; 0 if none did
  double wall_seconds = 0;
  double run_length = 0;  // simulated seconds
  double track_dt = 0;    // seconds between track points (the last one is at the run's end)
  std::vector<AgentResult> agents;
};

// One episode, step by step: the world rules of `simulate` with the controller outside (the
// Python API's Simulator drives it from Python). observations() are the current step's; advance()
// applies one command per agent (body frame, m/s) and moves to the next step. A non-finite
// command fails the episode as it fails a run of `autogdm bench`.
class Episode {
 public:
  Episode(const World& world, const SimOptions& options, const std::vector<Spawn>& spawns,
          uint64_t controller_seed);
  ~Episode();
  Episode(Episode&&) noexcept;
  Episode& operator=(Episode&&) noexcept;

  const RunInfo& info() const;  // what the controller's begin() gets
  bool finished() const;        // the run length is reached, or the episode failed
  long step_index() const;      // steps done so far
  long steps() const;           // steps in the run
  std::span<const Observation> observations() const;
  void advance(std::span<const Command> commands);
  void fail(const std::string& why);  // ends the episode as a failed run
  // The state so far, for monitoring: world positions, per-agent results (crashes, arrivals,
  // path lengths; distances are summed, not yet averaged), whether any agent reached the source.
  std::span<const Vec2> world_positions() const;
  const std::vector<AgentResult>& agents() const;
  bool reached() const;
  // The run's result, as `simulate` returns it; only once finished().
  const RunResult& result();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Scores a run that failed (ok false): no success, every agent's time to source the never time
// and first arrival the run length, path efficiency 0, and its average distance that of the run
// with the agents held where they were when it failed (their spawns when it failed before its
// first step). `spawns` and the world give those positions when the run has no agents recorded.
void score_failed_run(RunResult& r, const World& world, const SimOptions& options,
                      const std::vector<Spawn>& spawns);

// Runs one episode. A ControllerFailure thrown by the controller ends the run as failed (ok =
// false, failure = its message); other errors propagate.
RunResult simulate(const World& world, const SimOptions& options, Controller& controller,
                   const std::vector<Spawn>& spawns, uint64_t controller_seed);

Json run_result_to_json(const RunResult& r);
RunResult run_result_from_json(const Json& j);

}  // namespace autogdm
