#pragma once

#include "autogdm/pipeline/option_set.hpp"
#include "controller_spec.hpp"
#include "sim/simulator.hpp"
#include "sim/world.hpp"

namespace autogdm {

// The simulation protocol: what a run is (sim), what the world holds (world) and what plug-ins
// may spend (limits). Its options are shared by autogdm bench, autogdm evolve and Python.
struct SimProtocol {
  SimOptions sim;
  WorldOptions world;
  RunContext limits;
};

void declare_sim_options(OptionSet& options);
// Sets the options --rules names to that rule set's values, except those given explicitly.
void apply_rules(OptionSet& options);
// Checks them (throws naming the option) and returns them, whole or by part.
SimProtocol sim_protocol(const OptionSet& options);
SimOptions sim_options(const OptionSet& options);
WorldOptions world_options(const OptionSet& options);
RunContext run_limits(const OptionSet& options);

}  // namespace autogdm
