#include "sim_options.hpp"

namespace autogdm {

void declare_sim_options(OptionSet& o) {
  o.declare({"agents", "agents per run", 3LL});
  o.declare({"run_length", "seconds per run", 100.0});
  o.declare({"dt", "seconds per control step", 0.1});
  o.declare({"speed", "desired (and largest) speed, m/s", 0.5});
  o.declare(
      {"success_radius", "an agent this close to the source (horizontally) has found it, m", 1.5});
  o.declare({"flight_height", "metres; negative: the source's height", -1.0});
  o.declare({"laser_range", "laser ranger reach, m", 4.0});
  o.declare({"crash_laser", "a laser reading below this is a crash, m", 0.1});
  o.declare({"crash_agents", "two agents closer than this both crash, m", 0.5});
  o.declare({"velocity_gain", "P gain of the velocity controller, 1/s", 5.0});
  o.declare({"gas_update", "seconds between gas (and wind) reading updates; 0: every step", 1.0});
  o.declare({"gas_time", "hold (the frame at or before t) or linear (between frames)",
             std::string("hold")});
  o.declare(
      {"gas_start", "gas time at the start of a run, s (later than the last frame holds it)", 0.0});
  o.declare({"anemometer", "give controllers the wind at their position (from wind.h5)", true});
  o.declare({"range_noise", "standard deviation of relative positions between agents, m", 0.0});
  o.declare({"spawn_clearance", "least distance from a spawn to a wall, m", 0.5});
  o.declare({"spawn_min_source", "least distance from a spawn to the source, m", 3.0});
  o.declare({"step_timeout", "plug-ins: seconds a step may take", 1.0});
  o.declare({"run_timeout", "plug-ins: seconds a whole run may take", 600.0});
  o.declare(
      {"start_timeout", "exec: plug-ins: seconds to start and answer the begin message", 20.0});
}

SimOptions sim_options(const OptionSet& o) {
  const std::string& gas_time = o.get<std::string>("gas_time");
  if (gas_time != "hold" && gas_time != "linear")
    throw Error("--gas-time must be hold or linear, not '" + gas_time + "'");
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
  if (s.agents < 1) throw Error("--agents must be at least 1");
  if (!(s.dt > 0) || !(s.run_length >= s.dt) || !(s.speed > 0) || !(s.success_radius > 0))
    throw Error(
        "--dt, --run-length, --speed and --success-radius must be positive (run length >= dt)");
  if (!(s.laser_range > 0) || !(s.velocity_gain > 0) || s.gas_update < 0 || s.range_noise < 0)
    throw Error(
        "--laser-range and --velocity-gain must be positive, --gas-update and "
        "--range-noise not negative");
  return s;
}

WorldOptions world_options(const OptionSet& o) {
  WorldOptions w;
  w.flight_height = o.get<double>("flight_height");
  w.anemometer = o.get<bool>("anemometer");
  return w;
}

RunContext run_limits(const OptionSet& o) {
  RunContext c;
  c.step_timeout = o.get<double>("step_timeout");
  c.run_timeout = o.get<double>("run_timeout");
  c.start_timeout = o.get<double>("start_timeout");
  if (!(c.step_timeout > 0) || !(c.run_timeout > 0) || !(c.start_timeout > 0))
    throw Error("--step-timeout, --run-timeout and --start-timeout must be positive");
  return c;
}

}  // namespace autogdm
