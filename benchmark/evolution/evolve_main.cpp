// autogdm evolve: evolves a controller's parameters with pagmo2 on the generated environments.
#include <signal.h>

#include <iostream>

#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "evolution/evolution.hpp"
#include "sim/sim_options.hpp"

int main(int argc, char** argv) {
  using namespace autogdm;
  signal(SIGPIPE, SIG_IGN);
  OptionSet o("evolve");
  try {
    o.declare({"dataset", "a dataset folder (environment folders holding gas.h5)", std::string(),
               false, true, false});
    o.declare({"controller",
               "NAME[:PRESET][:PARAMS.json] or lib:PATH.so; its declared parameters are the genes",
               std::string("sniffy-bug")});
    o.declare({"out",
               "the best parameters (JSON); -history.csv/.png, -doping.csv/.png and "
               ".checkpoint.json beside it",
               std::string(), false, true, false});
    o.declare({"population", "genomes per generation", 50LL}, Bounds::at_least(2).at_most(100000));
    o.declare({"generations", "generations (the paper: 400)", 400LL},
              Bounds::at_least(1).at_most(1000000));
    o.declare({"environments", "environments drawn per generation", 10LL},
              Bounds::at_least(1).at_most(100000));
    o.declare({"doping", "draw hard environments more often (Eq. 7); else uniformly", false});
    o.declare({"collision_penalty",
               "cost added per agent that collided (the paper's prose: 1.0; its code: 0, "
               "commented out; --rules swarmulator sets 0, autogdm-1 1)",
               0.0},
              Bounds::at_least(0).at_most(1000000));
    o.declare({"crossover", "exponential crossover probability", 0.9},
              Bounds::at_least(0).at_most(1));
    o.declare({"mutation", "polynomial mutation probability", 0.1}, Bounds::at_least(0).at_most(1));
    o.declare({"mutation_index",
               "polynomial mutation distribution index (pagmo's param_m, 1 .. 100)", 1.0},
              Bounds::at_least(1).at_most(100));
    o.declare({"tournament", "tournament size of the selection", 2LL},
              Bounds::at_least(1).at_most(1000));
    o.declare({"seed", "seed of the initial population, draws, spawns and the algorithm", 1LL},
              Bounds::any());
    declare_sim_options(o);
    o.declare({"threads", "worker threads; 0 = all cores (results are the same for any count)", 0LL,
               false, false, false},
              Bounds::at_least(0).at_most(1024));
    o.declare({"quiet", "no progress on stderr", false, false, false, false});
    if (!o.parse_command_line(
            argc, argv,
            "autogdm evolve: evolve a controller's parameters with pagmo's simple "
            "genetic algorithm on a dataset (paper section III-D)"))
      return 0;
    EvolveConfig c;
    c.dataset = o.get<std::string>("dataset");
    c.out = o.get<std::string>("out");
    c.controller = o.get<std::string>("controller");
    c.population = int(o.get<long long>("population"));
    c.generations = int(o.get<long long>("generations"));
    c.environments = int(o.get<long long>("environments"));
    c.doping = o.get<bool>("doping");
    c.collision_penalty = o.get<double>("collision_penalty");
    c.crossover = o.get<double>("crossover");
    c.mutation = o.get<double>("mutation");
    c.mutation_index = o.get<double>("mutation_index");
    c.tournament = int(o.get<long long>("tournament"));
    c.seed = uint64_t(o.get<long long>("seed"));
    c.threads = int(o.get<long long>("threads"));
    c.quiet = o.get<bool>("quiet");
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
