#include "sim/sim_options.hpp"

#include <algorithm>

#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/option_binding.hpp"

namespace autogdm {

namespace {

using Binding = OptionBinding<SimProtocol>;

// Targets inside the protocol's parts: in(part)(&Part::member) binds that member of the part.
template <class Part>
auto in(Part& (*part)(SimProtocol&)) {
  return [part](auto member) {
    return [ part, member ](SimProtocol & p) -> auto& {
      return part(p).*member;
    };
  };
}
SimOptions& sim_part(SimProtocol& p) {
  return p.sim;
}
WorldOptions& world_part(SimProtocol& p) {
  return p.world;
}
RunContext& limits_part(SimProtocol& p) {
  return p.limits;
}
ProcessLimits& process_part(SimProtocol& p) {
  return p.limits.limits;
}
GasSensorSpec& sensor_part(SimProtocol& p) {
  return p.sim.gas_sensor;
}
AnemometerSpec& anemometer_part(SimProtocol& p) {
  return p.sim.anemometer;
}
const auto sim = in(sim_part);
const auto world = in(world_part);
const auto limits = in(limits_part);
const auto process = in(process_part);
const auto sensor = in(sensor_part);
const auto anemometer = in(anemometer_part);

// Every option of the protocol, in --help order, each bound to its field.
void bind(Binding& b) {
  b.add_choice({"rules",
                "world rule set: swarmulator (the Sniffy Bug paper's simulator code) or autogdm-1 "
                "(autogdm's earlier rules); each rule option below still overrides",
                std::string("swarmulator")},
               sim(&SimOptions::rules), {"swarmulator", "autogdm-1"});
  b.add({"agents", "agents per run", 3LL}, sim(&SimOptions::agents),
        Bounds::at_least(1).at_most(100));
  b.add({"run_length", "seconds per run", 100.0}, sim(&SimOptions::run_length),
        Bounds::above(0).at_most(100000));
  b.add({"dt", "seconds per control step", 0.1}, sim(&SimOptions::dt),
        Bounds::at_least(0.001).at_most(10));
  b.add({"speed", "desired (and largest) speed, m/s", 0.5}, sim(&SimOptions::speed),
        Bounds::above(0).at_most(50));
  b.add({"success_radius", "an agent this close to the source (horizontally) has found it, m", 1.5},
        sim(&SimOptions::success_radius), Bounds::above(0).at_most(1000));
  b.add({"flight_height", "metres; negative: the source's height", -1.0},
        world(&WorldOptions::flight_height), Bounds::at_least(-1000).at_most(100));
  b.add({"laser_range", "laser ranger reach, m; 0: the arena's diagonal", 0.0},
        sim(&SimOptions::laser_range), Bounds::at_least(0).at_most(10000));
  b.add({"laser_offset",
         "added to every laser reading, m; negative: half a cell on cell walls (a 1-cell wall "
         "read from its centre line, like the line wall it stands for), 0 on line walls",
         -1.0},
        sim(&SimOptions::laser_offset), Bounds::at_least(-10).at_most(10));
  b.add_choice({"walls", "auto (line_walls.csv when the environment has one), cells or lines",
                std::string("auto")},
               world(&WorldOptions::walls), {"auto", "cells", "lines"});
  b.add({"crash_laser", "a laser reading at or below this is a crash, m", 0.1},
        sim(&SimOptions::crash_laser), Bounds::at_least(0).at_most(10));
  b.add({"crash_agents", "two agents this close crash, m", 0.5}, sim(&SimOptions::crash_agents),
        Bounds::at_least(0).at_most(100));
  b.add_choice(
      {"crash_check",
       "before-move (the agent does not move while a reading or gap is under its limit) or "
       "after-move (checked at the new position)",
       std::string("before-move")},
      sim(&SimOptions::crash_before_move), {"before-move", "after-move"}, "before-move");
  b.add_choice({"crashed_agents",
                "visible (crashed agents keep sensing, broadcasting and being avoided) or removed",
                std::string("visible")},
               sim(&SimOptions::crashed_visible), {"visible", "removed"}, "visible");
  b.add_choice(
      {"dynamics",
       "particle-oriented-xy (per-axis saturation, acceleration = gain x velocity error) or "
       "point-mass (speed clamp, velocity blended by gain x dt)",
       std::string("particle-oriented-xy")},
      sim(&SimOptions::particle_dynamics), {"particle-oriented-xy", "point-mass"},
      "particle-oriented-xy");
  b.add_choice({"clock",
                "after-agent-0 (agents 1.. see the time after agent 0's step, as Swarmulator's "
                "sequential clock) or shared",
                std::string("after-agent-0")},
               sim(&SimOptions::clock_after_first), {"after-agent-0", "shared"}, "after-agent-0");
  b.add({"velocity_gain", "gain of the velocity response, 1/s", 1.0},
        sim(&SimOptions::velocity_gain), Bounds::above(0).at_most(1e9));
  b.add({"gas_update", "seconds between gas (and wind) reading updates; 0: every step", 0.0},
        sim(&SimOptions::gas_update), Bounds::at_least(0).at_most(10000));
  b.add_choice({"gas_sampling", "cell (the value of the cell holding the agent) or bilinear",
                std::string("cell")},
               sim(&SimOptions::gas_cell_lookup), {"cell", "bilinear"}, "cell");
  b.add({"gas_quantum",
         "readings truncated to multiples of this, ppm (GADEN's integer 1e-3 ppm); 0: none", 0.001},
        sim(&SimOptions::gas_quantum), Bounds::at_least(0).at_most(1000000));
  b.add_choice({"gas_time", "hold (the frame at or before t) or linear (between frames)",
                std::string("hold")},
               sim(&SimOptions::gas_linear), {"hold", "linear"}, "linear");
  b.add(
      {"gas_start", "gas time at the start of a run, s (later than the last frame holds it)", 0.0},
      sim(&SimOptions::gas_start), Bounds::at_least(0).at_most(1000000));
  b.add({"anemometer", "give controllers the wind at their position (from wind.h5)", true},
        world(&WorldOptions::anemometer));
  b.add({"range_noise", "standard deviation of relative positions between agents, m", 0.0},
        sim(&SimOptions::range_noise), Bounds::at_least(0).at_most(100));
  b.add_choice({"gas_sensor",
                "ideal (the concentration, ppm), mox (metal oxide: lagged, log-log sensitivity, "
                "noise; reading R_air/R_s - 1), pid (fast lag, offset, noise; ppm), gaden-mox "
                "(GADEN's MOX model: response curve, then its rise/decay filter) or gaden-pid "
                "(GADEN's PID); docs/benchmark.md",
                std::string("ideal")},
               sensor(&GasSensorSpec::model), {"ideal", "mox", "pid", "gaden-mox", "gaden-pid"});
  b.add_choice(
      {"gaden_sensor", "gaden-mox: the Figaro type GADEN characterises", std::string("TGS2620")},
      sensor(&GasSensorSpec::gaden_sensor),
      {"TGS2620", "TGS2600", "TGS2611", "TGS2610", "TGS2612"});
  b.add_choice({"gaden_output",
                "gaden-mox: the reading: response (R_air/R_s - 1, rising with gas), ratio "
                "(R_s/R_0) or ohm (R_s, GADEN's raw value)",
                std::string("response")},
               sensor(&GasSensorSpec::gaden_output), {"response", "ratio", "ohm"});
  b.add({"gaden_pid_correction",
         "gaden-pid: divide by GADEN's correction factor of the gas (11.7 eV lamp)", false},
        sensor(&GasSensorSpec::gaden_pid_correction));
  b.add({"sensor_rate", "gas readings per second, held between; 0: every step", 0.0},
        sensor(&GasSensorSpec::rate_hz), Bounds::at_least(0).at_most(10000));
  b.add({"mox_rise_s", "mox: time constant while the gas rises, s (TGS2620, GADEN)", 2.96},
        sensor(&GasSensorSpec::rise_s), Bounds::above(0).at_most(10000));
  b.add({"mox_decay_s", "mox: time constant while it falls, s (TGS2620, GADEN)", 15.71},
        sensor(&GasSensorSpec::decay_s), Bounds::above(0).at_most(10000));
  b.add({"mox_a", "mox: Rs/R0 = A c^B, A (TGS2620 to ethanol)", 62.32},
        sensor(&GasSensorSpec::mox_a), Bounds::above(0).at_most(1000000));
  b.add({"mox_b", "mox: Rs/R0 = A c^B, B (negative)", -0.7155}, sensor(&GasSensorSpec::mox_b),
        Bounds::at_least(-100).below(0));
  b.add({"mox_air", "mox: Rs/R0 in clean air", 21.0}, sensor(&GasSensorSpec::mox_air),
        Bounds::above(0).at_most(1000000));
  b.add({"mox_noise", "mox: relative standard deviation of Rs/R0", 0.01},
        sensor(&GasSensorSpec::mox_noise), Bounds::at_least(0).at_most(10));
  b.add({"pid_tau_s", "pid: time constant, s", 0.2}, sensor(&GasSensorSpec::pid_tau_s),
        Bounds::at_least(0).at_most(10000));
  b.add({"pid_offset", "pid: offset added to readings, ppm", 0.0},
        sensor(&GasSensorSpec::pid_offset_ppm), Bounds::at_least(-1000000).at_most(1000000));
  b.add({"pid_noise", "pid: standard deviation of readings, ppm", 0.05},
        sensor(&GasSensorSpec::pid_noise_ppm), Bounds::at_least(0).at_most(1000000));
  b.add({"anemometer_noise", "standard deviation of each wind component read, m/s", 0.0},
        anemometer(&AnemometerSpec::noise), Bounds::at_least(0).at_most(100));
  b.add({"anemometer_threshold", "wind read slower than this reads calm, m/s", 0.0},
        anemometer(&AnemometerSpec::threshold), Bounds::at_least(0).at_most(100));
  b.add({"spawn_clearance", "least distance from a spawn to a wall, m", 0.5},
        sim(&SimOptions::spawn_clearance), Bounds::at_least(0).at_most(100));
  b.add({"spawn_min_source", "least distance from a spawn to the source, m", 3.0},
        sim(&SimOptions::spawn_min_source), Bounds::at_least(0).at_most(10000));
  b.add({"never_time",
         "seconds an agent that never reaches the source counts in the mean time to source; "
         "0: the run length (the paper's analysis: 100)",
         100.0},
        sim(&SimOptions::never_time), Bounds::at_least(0).at_most(1000000));
  b.add({"spawn_min_gap", "least distance between two spawns, m (more than --crash-agents)", 0.8},
        sim(&SimOptions::spawn_min_gap), Bounds::at_least(0).at_most(100));
  b.add_choice({"spawns",
                "auto (an imported environment's free points drawn as Swarmulator's in_area start, "
                "else random), random, or env (the environment's fixed spawn_pnts, every repeat)",
                std::string("auto")},
               sim(&SimOptions::spawns), {"auto", "random", "env"});
  b.add({"step_timeout", "plug-ins: seconds a step may take", 1.0},
        limits(&RunContext::step_timeout), Bounds::above(0).at_most(3600));
  b.add({"run_timeout", "plug-ins: seconds a whole run may take", 600.0},
        limits(&RunContext::run_timeout), Bounds::above(0).at_most(1000000));
  b.add({"start_timeout",
         "plug-ins: seconds to start (exec: and answer the begin message, lib: load)", 20.0},
        limits(&RunContext::start_timeout), Bounds::above(0).at_most(3600));
  b.add({"plugin_memory",
         "plug-ins (lib: and exec:): memory their processes may allocate (RLIMIT_DATA), MiB; 0: "
         "none",
         4096.0},
        process(&ProcessLimits::memory_mb), Bounds::at_least(64).at_most(10000000).or_value(0));
  b.add_choice(
      {"lib_isolation",
       "process (each lib: plug-in runs in a host process of its own, one per run; it can "
       "return commands, nothing else) or none (loaded into bench: a function call per step, "
       "but it runs unguarded, with no time limits: trusted plug-ins only)",
       std::string("process")},
      limits(&RunContext::lib_in_process), {"process", "none"}, "none");
  b.add_choice(
      {"py_isolation",
       "none (py: classes run inside bench: fast, but trusted code, so marked trusted in the "
       "report) or host (each run in python3 -m autogdm.controller_host, confined as exec: "
       "programs are; the default with --suite)",
       std::string("none")},
      limits(&RunContext::py_in_host), {"none", "host"}, "host");
  b.add(
      {"plugin_log_limit",
       "plug-ins: largest stdout/stderr log a run keeps, MiB (the rest is dropped); 0: none", 64.0},
      process(&ProcessLimits::log_mb), Bounds::at_least(0).at_most(1000000));
  b.add({"plugin_read",
         "plug-ins (lib:, exec:, confined py:): more files and folders they may read, "
         "':'-separated (besides the system's folders and their own files; never the dataset "
         "or the report)",
         std::string("")},
        process(&ProcessLimits::read_paths));
}

}  // namespace

void declare_sim_options(OptionSet& o) {
  Binding::declare(o, bind);
}

void apply_rules(OptionSet& o) {
  for (const auto& [name, text] : rule_preset(o.get<std::string>("rules"))) {
    if (o.has(name) && o.source(name) == OptionSource::kDefault)
      o.set_text(name, text, OptionSource::kPreset);
  }
}

SimProtocol sim_protocol(const OptionSet& o) {
  SimProtocol p = Binding::read(o, bind);
  SimOptions& s = p.sim;
  s.spawn_max_gap = std::max(s.spawn_max_gap, s.spawn_min_gap + 0.5);
  validate(s.gas_sensor);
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
  // CPU seconds per plug-in process, behind the wall-clock limits: a run's and its start's, and
  // ten seconds for the process's own start and end.
  RunContext& c = p.limits;
  c.limits.cpu_s = c.run_timeout + c.start_timeout + 10;
  return p;
}

SimOptions sim_options(const OptionSet& o) {
  return sim_protocol(o).sim;
}
WorldOptions world_options(const OptionSet& o) {
  return sim_protocol(o).world;
}
RunContext run_limits(const OptionSet& o) {
  return sim_protocol(o).limits;
}

}  // namespace autogdm
