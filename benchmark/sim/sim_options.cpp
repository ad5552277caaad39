#include "sim/sim_options.hpp"

#include <algorithm>

#include "autogdm/formats/number_format.hpp"

namespace autogdm {

void declare_sim_options(OptionSet& o) {
  o.declare({"rules",
             "world rule set: swarmulator (the Sniffy Bug paper's simulator code) or autogdm-1 "
             "(autogdm's earlier rules); each rule option below still overrides",
             std::string("swarmulator")});
  o.declare({"agents", "agents per run", 3LL}, Bounds::at_least(1).at_most(100));
  o.declare({"run_length", "seconds per run", 100.0}, Bounds::above(0).at_most(100000));
  o.declare({"dt", "seconds per control step", 0.1}, Bounds::at_least(0.001).at_most(10));
  o.declare({"speed", "desired (and largest) speed, m/s", 0.5}, Bounds::above(0).at_most(50));
  o.declare(
      {"success_radius", "an agent this close to the source (horizontally) has found it, m", 1.5},
      Bounds::above(0).at_most(1000));
  o.declare({"flight_height", "metres; negative: the source's height", -1.0},
            Bounds::at_least(-1000).at_most(100));
  o.declare({"laser_range", "laser ranger reach, m; 0: the arena's diagonal", 0.0},
            Bounds::at_least(0).at_most(10000));
  o.declare({"laser_offset",
             "added to every laser reading, m; negative: half a cell on cell walls (a 1-cell wall "
             "read from its centre line, like the line wall it stands for), 0 on line walls",
             -1.0},
            Bounds::at_least(-10).at_most(10));
  o.declare({"walls", "auto (line_walls.csv when the environment has one), cells or lines",
             std::string("auto")});
  o.declare({"crash_laser", "a laser reading at or below this is a crash, m", 0.1},
            Bounds::at_least(0).at_most(10));
  o.declare({"crash_agents", "two agents this close crash, m", 0.5},
            Bounds::at_least(0).at_most(100));
  o.declare({"crash_check",
             "before-move (the agent does not move while a reading or gap is under its limit) or "
             "after-move (checked at the new position)",
             std::string("before-move")});
  o.declare({"crashed_agents",
             "visible (crashed agents keep sensing, broadcasting and being avoided) or removed",
             std::string("visible")});
  o.declare({"dynamics",
             "particle-oriented-xy (per-axis saturation, acceleration = gain x velocity error) or "
             "point-mass (speed clamp, velocity blended by gain x dt)",
             std::string("particle-oriented-xy")});
  o.declare({"clock",
             "after-agent-0 (agents 1.. see the time after agent 0's step, as Swarmulator's "
             "sequential clock) or shared",
             std::string("after-agent-0")});
  o.declare({"velocity_gain", "gain of the velocity response, 1/s", 1.0},
            Bounds::above(0).at_most(1e9));
  o.declare({"gas_update", "seconds between gas (and wind) reading updates; 0: every step", 0.0},
            Bounds::at_least(0).at_most(10000));
  o.declare({"gas_sampling", "cell (the value of the cell holding the agent) or bilinear",
             std::string("cell")});
  o.declare(
      {"gas_quantum",
       "readings truncated to multiples of this, ppm (GADEN's integer 1e-3 ppm); 0: none", 0.001},
      Bounds::at_least(0).at_most(1000000));
  o.declare({"gas_time", "hold (the frame at or before t) or linear (between frames)",
             std::string("hold")});
  o.declare(
      {"gas_start", "gas time at the start of a run, s (later than the last frame holds it)", 0.0},
      Bounds::at_least(0).at_most(1000000));
  o.declare({"anemometer", "give controllers the wind at their position (from wind.h5)", true});
  o.declare({"range_noise", "standard deviation of relative positions between agents, m", 0.0},
            Bounds::at_least(0).at_most(100));
  o.declare({"gas_sensor",
             "ideal (the concentration, ppm), mox (metal oxide: lagged, log-log sensitivity, "
             "noise; reading R_air/R_s - 1) or pid (fast lag, offset, noise; ppm); "
             "docs/benchmark.md",
             std::string("ideal")});
  o.declare({"sensor_rate", "gas readings per second, held between; 0: every step", 0.0},
            Bounds::at_least(0).at_most(10000));
  o.declare({"mox_rise_s", "mox: time constant while the gas rises, s (TGS2620, GADEN)", 2.96},
            Bounds::above(0).at_most(10000));
  o.declare({"mox_decay_s", "mox: time constant while it falls, s (TGS2620, GADEN)", 15.71},
            Bounds::above(0).at_most(10000));
  o.declare({"mox_a", "mox: Rs/R0 = A c^B, A (TGS2620 to ethanol)", 62.32},
            Bounds::above(0).at_most(1000000));
  o.declare({"mox_b", "mox: Rs/R0 = A c^B, B (negative)", -0.7155},
            Bounds::at_least(-100).below(0));
  o.declare({"mox_air", "mox: Rs/R0 in clean air", 21.0}, Bounds::above(0).at_most(1000000));
  o.declare({"mox_noise", "mox: relative standard deviation of Rs/R0", 0.01},
            Bounds::at_least(0).at_most(10));
  o.declare({"pid_tau_s", "pid: time constant, s", 0.2}, Bounds::at_least(0).at_most(10000));
  o.declare({"pid_offset", "pid: offset added to readings, ppm", 0.0},
            Bounds::at_least(-1000000).at_most(1000000));
  o.declare({"pid_noise", "pid: standard deviation of readings, ppm", 0.05},
            Bounds::at_least(0).at_most(1000000));
  o.declare({"anemometer_noise", "standard deviation of each wind component read, m/s", 0.0},
            Bounds::at_least(0).at_most(100));
  o.declare({"anemometer_threshold", "wind read slower than this reads calm, m/s", 0.0},
            Bounds::at_least(0).at_most(100));
  o.declare({"spawn_clearance", "least distance from a spawn to a wall, m", 0.5},
            Bounds::at_least(0).at_most(100));
  o.declare({"spawn_min_source", "least distance from a spawn to the source, m", 3.0},
            Bounds::at_least(0).at_most(10000));
  o.declare({"never_time",
             "seconds an agent that never reaches the source counts in the mean time to source; "
             "0: the run length (the paper's analysis: 100)",
             100.0},
            Bounds::at_least(0).at_most(1000000));
  o.declare(
      {"spawn_min_gap", "least distance between two spawns, m (more than --crash-agents)", 0.8},
      Bounds::at_least(0).at_most(100));
  o.declare({"spawns",
             "auto (an imported environment's free points drawn as Swarmulator's in_area start, "
             "else random), random, or env (the environment's fixed spawn_pnts, every repeat)",
             std::string("auto")});
  o.declare({"step_timeout", "plug-ins: seconds a step may take", 1.0},
            Bounds::above(0).at_most(3600));
  o.declare({"run_timeout", "plug-ins: seconds a whole run may take", 600.0},
            Bounds::above(0).at_most(1000000));
  o.declare({"start_timeout",
             "plug-ins: seconds to start (exec: and answer the begin message, lib: load)", 20.0},
            Bounds::above(0).at_most(3600));
  o.declare(
      {"plugin_memory",
       "plug-ins (lib: and exec:): memory their processes may allocate (RLIMIT_DATA), MiB; 0: "
       "none",
       4096.0},
      Bounds::at_least(64).at_most(10000000).or_value(0));
  o.declare({"lib_isolation",
             "process (each lib: plug-in runs in a host process of its own, one per run; it can "
             "return commands, nothing else) or none (loaded into bench: a function call per step, "
             "but it runs unguarded, with no time limits: trusted plug-ins only)",
             std::string("process")});
  o.declare(
      {"plugin_log_limit",
       "plug-ins: largest stdout/stderr log a run keeps, MiB (the rest is dropped); 0: none", 64.0},
      Bounds::at_least(0).at_most(1000000));
}

void apply_rules(OptionSet& o) {
  for (const auto& [name, text] : rule_preset(o.get<std::string>("rules"))) {
    if (o.has(name) && o.source(name) == OptionSource::kDefault)
      o.set_text(name, text, OptionSource::kPreset);
  }
}

namespace {
const std::string& one_of(const OptionSet& o, const std::string& name,
                          std::initializer_list<const char*> allowed) {
  const std::string& v = o.get<std::string>(name);
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += (list.empty() ? "" : ", ") + std::string(a);
  }
  std::string dashed = name;
  std::replace(dashed.begin(), dashed.end(), '_', '-');
  throw Error("--" + dashed + " must be one of " + list + ", not '" + v + "'");
}
}  // namespace

SimOptions sim_options(const OptionSet& o) {
  const std::string& gas_time = one_of(o, "gas_time", {"hold", "linear"});
  SimOptions s;
  s.agents = int(o.get<long long>("agents"));
  s.run_length = o.get<double>("run_length");
  s.dt = o.get<double>("dt");
  s.speed = o.get<double>("speed");
  s.success_radius = o.get<double>("success_radius");
  s.laser_range = o.get<double>("laser_range");
  s.crash_laser = o.get<double>("crash_laser");
  s.crash_agents = o.get<double>("crash_agents");
  s.velocity_gain = o.get<double>("velocity_gain");
  s.gas_update = o.get<double>("gas_update");
  s.gas_linear = gas_time == "linear";
  s.gas_start = o.get<double>("gas_start");
  s.range_noise = o.get<double>("range_noise");
  s.spawn_clearance = o.get<double>("spawn_clearance");
  s.spawn_min_source = o.get<double>("spawn_min_source");
  s.rules = one_of(o, "rules", {"swarmulator", "autogdm-1"});
  s.particle_dynamics =
      one_of(o, "dynamics", {"particle-oriented-xy", "point-mass"}) == "particle-oriented-xy";
  s.crash_before_move = one_of(o, "crash_check", {"before-move", "after-move"}) == "before-move";
  s.crashed_visible = one_of(o, "crashed_agents", {"visible", "removed"}) == "visible";
  s.gas_cell_lookup = one_of(o, "gas_sampling", {"cell", "bilinear"}) == "cell";
  s.gas_quantum = o.get<double>("gas_quantum");
  s.never_time = o.get<double>("never_time");
  s.clock_after_first = one_of(o, "clock", {"after-agent-0", "shared"}) == "after-agent-0";
  s.laser_offset = o.get<double>("laser_offset");
  s.spawn_min_gap = o.get<double>("spawn_min_gap");
  s.spawn_max_gap = std::max(s.spawn_max_gap, s.spawn_min_gap + 0.5);
  s.spawns = one_of(o, "spawns", {"auto", "random", "env"});
  GasSensorSpec& g = s.gas_sensor;
  g.model = one_of(o, "gas_sensor", {"ideal", "mox", "pid"});
  g.rate_hz = o.get<double>("sensor_rate");
  g.rise_s = o.get<double>("mox_rise_s");
  g.decay_s = o.get<double>("mox_decay_s");
  g.mox_a = o.get<double>("mox_a");
  g.mox_b = o.get<double>("mox_b");
  g.mox_air = o.get<double>("mox_air");
  g.mox_noise = o.get<double>("mox_noise");
  g.pid_tau_s = o.get<double>("pid_tau_s");
  g.pid_offset_ppm = o.get<double>("pid_offset");
  g.pid_noise_ppm = o.get<double>("pid_noise");
  validate(g);
  s.anemometer.noise = o.get<double>("anemometer_noise");
  s.anemometer.threshold = o.get<double>("anemometer_threshold");
  validate(s.anemometer);
  if (!(s.spawn_min_gap > s.crash_agents))
    throw Error("--spawn-min-gap (" + format_number(s.spawn_min_gap) +
                " m) must exceed --crash-agents (" + format_number(s.crash_agents) +
                " m), or agents could start crashed");
  if (!(s.run_length >= s.dt))
    throw Error("--run-length " + format_number(s.run_length) + " s is shorter than one --dt " +
                format_number(s.dt) + " s step");
  // Steps a run takes, before any: each is a controller call per agent.
  if (s.run_length / s.dt > 1e7)
    throw Error("--run-length " + format_number(s.run_length) + " s at --dt " +
                format_number(s.dt) + " s is " + format_significant(s.run_length / s.dt, 3) +
                " steps per run; at most 1e7 (a larger --dt or a shorter run)");
  return s;
}

WorldOptions world_options(const OptionSet& o) {
  WorldOptions w;
  w.flight_height = o.get<double>("flight_height");
  w.anemometer = o.get<bool>("anemometer");
  w.walls = one_of(o, "walls", {"auto", "cells", "lines"});
  return w;
}

RunContext run_limits(const OptionSet& o) {
  RunContext c;
  c.step_timeout = o.get<double>("step_timeout");
  c.run_timeout = o.get<double>("run_timeout");
  c.start_timeout = o.get<double>("start_timeout");
  c.lib_in_process = one_of(o, "lib_isolation", {"process", "none"}) == "none";
  c.limits.memory_mb = o.get<double>("plugin_memory");
  c.limits.log_mb = o.get<double>("plugin_log_limit");
  // CPU seconds per plug-in process, behind the wall-clock limits: a run's and its start's, and
  // ten seconds for the process's own start and end.
  c.limits.cpu_s = c.run_timeout + c.start_timeout + 10;
  return c;
}

}  // namespace autogdm
