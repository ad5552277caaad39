#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/pipeline/random.hpp"
#include "controller_spec.hpp"
#include "sim/simulator.hpp"
#include "sim/world.hpp"

namespace autogdm {

// Doping (paper section III-D, Eq. 7). history[i] holds the population's median cost on
// environment i each time it was drawn. D(i) is the mean of its last three medians; an environment
// without history gets the mean difficulty of those with one (1 when none has); P(i) = D(i) / sum
// D.
std::vector<double> doping_probabilities(const std::vector<std::vector<double>>& history);

// k distinct environments drawn one after another, each with probability proportional to p among
// those not drawn yet (all of them, in order, when k >= p.size()).
std::vector<size_t> draw_environments(const std::vector<double>& p, size_t k, Rng& rng);

struct EvolveConfig {
  std::filesystem::path dataset;
  std::filesystem::path out;  // the best parameters, JSON; siblings for history, plots, checkpoint
  std::string controller = "sniffy-bug";
  int population = 50;
  int generations = 400;
  int environments = 10;  // per generation
  bool doping = false;
  uint64_t seed = 1;
  int threads = 0;
  double collision_penalty = 1.0;
  double crossover = 0.9, mutation = 0.1;
  double mutation_index = 1;  // polynomial mutation's distribution index (pagmo's param_m)
  int tournament = 2;
  SimOptions sim;
  WorldOptions world;
  RunContext limits;
  Json options = Json::object();  // the resolved options, for provenance and resume checks
  bool quiet = false;
};

struct GenerationRecord {
  int generation = 0;
  double best = 0, median = 0, mean = 0, worst = 0;
  std::vector<size_t> environments;  // drawn this generation
  double wall_seconds = 0;
};

struct EvolveResult {
  std::vector<std::string> genes;  // parameter names, genome order
  std::vector<double> best;        // the best genome of the final population
  double best_cost = 0;
  std::vector<GenerationRecord> history;
  std::vector<std::string> environments;  // names, dataset order
  std::vector<double> doping;             // final P(i)
  bool resumed = false;
  int resumed_at = 0;
};

// Evolves the controller's evolvable parameters with pagmo's simple genetic algorithm, one
// generation at a time: each generation draws its environments (doped or uniform) and fresh spawns,
// evaluates the whole population on them (cost = average distance to source + the penalty for
// each agent that collided, averaged over agents and runs), then runs one pagmo sga generation
// whose offspring are evaluated on the same draws. After each generation a checkpoint (OUT with
// .checkpoint.json) makes a rerun of the same command resume and end exactly as an uninterrupted
// run; the results do not depend on the thread count. Writes OUT and its siblings.
EvolveResult evolve(const EvolveConfig& config);

}  // namespace autogdm
