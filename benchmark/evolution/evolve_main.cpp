// autogdm evolve: evolves a controller's parameters with pagmo2 on the generated environments.
#include <signal.h>
#include <sys/prctl.h>

#include <iostream>

#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/option_binding.hpp"
#include "evolution/evolution.hpp"
#include "sim/sim_options.hpp"

namespace {

using autogdm::Bounds;
using autogdm::EvolveConfig;
using Binding = autogdm::OptionBinding<EvolveConfig>;

// The search's options (before the simulation protocol's, in --help and in the record).
void bind_search(Binding& b) {
  b.add({"dataset", "a dataset folder (environment folders holding gas.h5)", std::string(), false,
         true, false},
        &EvolveConfig::dataset);
  b.add({"controller",
         "NAME[:PRESET][:PARAMS.json] or lib:PATH.so; its declared parameters are the genes",
         std::string("sniffy-bug")},
        &EvolveConfig::controller);
  b.add({"out",
         "the best parameters (JSON); -history.csv/.png, -doping.csv/.png and "
         ".checkpoint.json beside it",
         std::string(), false, true, false},
        &EvolveConfig::out);
  b.add({"population", "genomes per generation", 50LL}, &EvolveConfig::population,
        Bounds::at_least(2).at_most(100000));
  b.add({"generations", "generations (the paper: 400)", 400LL}, &EvolveConfig::generations,
        Bounds::at_least(1).at_most(1000000));
  b.add({"environments", "environments drawn per generation", 10LL}, &EvolveConfig::environments,
        Bounds::at_least(1).at_most(100000));
  b.add({"doping", "draw hard environments more often (Eq. 7); else uniformly", false},
        &EvolveConfig::doping);
  b.add({"collision_penalty",
         "cost added per agent that collided (the paper's prose: 1.0; its code: 0, "
         "commented out; --rules swarmulator sets 0, autogdm-1 1)",
         0.0},
        &EvolveConfig::collision_penalty, Bounds::at_least(0).at_most(1000000));
  b.add({"crossover", "exponential crossover probability", 0.9}, &EvolveConfig::crossover,
        Bounds::at_least(0).at_most(1));
  b.add({"mutation", "polynomial mutation probability", 0.1}, &EvolveConfig::mutation,
        Bounds::at_least(0).at_most(1));
  b.add(
      {"mutation_index", "polynomial mutation distribution index (pagmo's param_m, 1 .. 100)", 1.0},
      &EvolveConfig::mutation_index, Bounds::at_least(1).at_most(100));
  b.add({"tournament", "tournament size of the selection", 2LL}, &EvolveConfig::tournament,
        Bounds::at_least(1).at_most(1000));
  b.add({"seed", "seed of the initial population, draws, spawns and the algorithm", 1LL},
        &EvolveConfig::seed, Bounds::any());
}

// How it runs (not part of the result).
void bind_run(Binding& b) {
  b.add({"threads", "worker threads; 0 = all cores (results are the same for any count)", 0LL,
         false, false, false},
        &EvolveConfig::threads, Bounds::at_least(0).at_most(1024));
  b.add({"quiet", "no progress on stderr", false, false, false, false}, &EvolveConfig::quiet);
}

}  // namespace

int main(int argc, char** argv) {
  // Not dumpable: no process of the same user (a plug-in's among them) may open this one's
  // /proc/PID/mem or ptrace it; plug-ins are confined besides (docs/plugins.md).
  prctl(PR_SET_DUMPABLE, 0, 0, 0, 0);
  using namespace autogdm;
  signal(SIGPIPE, SIG_IGN);
  OptionSet o("evolve");
  try {
    Binding::declare(o, bind_search);
    declare_sim_options(o);
    Binding::declare(o, bind_run);
    if (!o.parse_command_line(
            argc, argv,
            "autogdm evolve: evolve a controller's parameters with pagmo's simple "
            "genetic algorithm on a dataset (paper section III-D)"))
      return 0;
    EvolveConfig c = Binding::read(o, bind_search);
    EvolveConfig run = Binding::read(o, bind_run);
    c.threads = run.threads;
    c.quiet = run.quiet;
    apply_rules(o);
    c.sim = sim_options(o);
    c.world = world_options(o);
    c.limits = run_limits(o);
    if (c.tournament > c.population) throw Error("--tournament must be 1 .. --population");
    c.options = o.to_json();
    EvolveResult r = evolve(c);
    std::cout << "best cost " << format_significant(r.best_cost, 4) << " after " << c.generations
              << " generations; parameters in " << c.out.string() << '\n';
    for (size_t n = 0; n < r.genes.size(); ++n)
      std::cout << "  " << r.genes[n] << " = " << format_significant(r.best[n], 5) << '\n';
    return 0;
  } catch (const Error& e) {
    std::cerr << "autogdm evolve: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "autogdm evolve: unexpected error: " << e.what() << '\n';
    return 1;
  }
}
