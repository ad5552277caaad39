#pragma once

#include <string>
#include <vector>

#include "controller.hpp"
#include "world.hpp"

namespace autogdm {

// The protocol of one benchmark run (REFERENCE.md section 4; defaults are the paper's).
struct SimOptions {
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
  double spawn_clearance = 0.5;  // least distance from a spawn to a wall
  double spawn_min_source = 3;   // least distance from a spawn to the source
  double spawn_min_gap = 0.5, spawn_max_gap = 1.5;  // between an agent and its nearest neighbour
  double track_every = 0;  // seconds between recorded track points; 0: none
};

struct Spawn {
  Vec2 position;
  double heading = 0;  // the constant yaw, radians
};

// Spawns for one (environment, repeat): in the source's free region, clear of walls, at least
// spawn_min_source from the source, each agent spawn_min_gap .. spawn_max_gap from its nearest
// other agent, random headings. Depends only on the world and the seed, never on the controller.
std::vector<Spawn> draw_spawns(const World& world, const SimOptions& options, uint64_t seed);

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
  std::vector<Vec2> track;     // world positions every track_every seconds
};

struct RunResult {
  std::string environment;
  int repeat = 0;
  bool ok = true;
  std::string failure;  // why a run did not finish (a plug-in's crash, time-out, bad answer)
  bool success = false;
  double time_to_source = 0;
  double avg_distance = 0;
  int collisions = 0;
  double path_efficiency = 0;  // of the first agent to reach the source; 0 if none did
  double wall_seconds = 0;
  std::vector<AgentResult> agents;
};

// Runs one episode. A ControllerFailure thrown by the controller ends the run as failed (ok =
// false, failure = its message); other errors propagate.
RunResult simulate(const World& world, const SimOptions& options, Controller& controller,
                   const std::vector<Spawn>& spawns, uint64_t controller_seed);

Json run_result_to_json(const RunResult& r);
RunResult run_result_from_json(const Json& j);

}  // namespace autogdm
