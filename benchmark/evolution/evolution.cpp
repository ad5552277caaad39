#include "evolution/evolution.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <sstream>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/png_file.hpp"
#include "autogdm/pipeline/parallel.hpp"
#include "autogdm/pipeline/version.hpp"
#include "bench_runner.hpp"
#include "controllers/builtin.hpp"

namespace autogdm {
namespace fs = std::filesystem;

std::vector<double> doping_probabilities(const std::vector<std::vector<double>>& history) {
  std::vector<double> d(history.size(), -1);
  double sum = 0;
  int known = 0;
  for (size_t i = 0; i < history.size(); ++i) {
    const std::vector<double>& h = history[i];
    if (h.empty()) continue;
    size_t n = std::min<size_t>(3, h.size());
    d[i] = std::accumulate(h.end() - long(n), h.end(), 0.0) / double(n);
    sum += d[i];
    ++known;
  }
  double fill = known ? sum / known : 1.0;
  double total = 0;
  for (double& x : d) {
    if (x < 0) x = fill;
    total += x;
  }
  std::vector<double> p(d.size(), 1.0 / double(std::max<size_t>(1, d.size())));
  if (total > 0)
    for (size_t i = 0; i < d.size(); ++i) p[i] = d[i] / total;
  return p;
}

std::vector<size_t> draw_environments(const std::vector<double>& p, size_t k, Rng& rng) {
  std::vector<size_t> drawn;
  if (k >= p.size()) {
    drawn.resize(p.size());
    std::iota(drawn.begin(), drawn.end(), size_t(0));
    return drawn;
  }
  std::vector<double> weight = p;
  for (size_t draw = 0; draw < k; ++draw) {
    double total = std::accumulate(weight.begin(), weight.end(), 0.0);
    double u = rng.uniform() * total;
    size_t pick = 0;
    for (double acc = 0; pick < weight.size(); ++pick) {
      if (weight[pick] <= 0) continue;
      acc += weight[pick];
      if (u < acc) break;
    }
    if (pick >= weight.size())  // rounding at the very end: the last one still in the draw
      for (pick = weight.size(); pick-- > 0 && weight[pick] <= 0;) {
      }
    drawn.push_back(pick);
    weight[pick] = 0;
  }
  return drawn;
}

namespace {

// What one generation evaluates on: the drawn environments and their spawn seeds.
struct Draws {
  int generation = 0;
  std::vector<size_t> environments;
};

// Runs genomes on the current draws, many at once on the thread pool.
class Evaluator {
 public:
  Evaluator(const EvolveConfig& config, std::vector<World> worlds, ControllerSpec spec,
            std::vector<size_t> genes)
      : config_(config),
        worlds_(std::move(worlds)),
        spec_(std::move(spec)),
        params_(spec_.parameters()),
        genes_(std::move(genes)),
        pool_(config.threads > 0 ? config.threads : default_threads()) {}

  void set_draws(Draws draws) {
    draws_ = std::move(draws);
    spawns_.clear();
    for (size_t j = 0; j < draws_.environments.size(); ++j) {
      const World& w = worlds_[draws_.environments[j]];
      spawns_.push_back(spawns_for(w, config_.sim, seed_of(j)));
    }
  }
  const Draws& draws() const { return draws_; }

  // costs[g][j]: genome g on draw j.
  std::vector<std::vector<double>> costs(const std::vector<std::vector<double>>& genomes) {
    size_t k = draws_.environments.size();
    std::vector<std::vector<double>> out(genomes.size(), std::vector<double>(k, 0.0));
    std::atomic<size_t> next{0};
    std::vector<std::string> errors(genomes.size() * k);
    pool_.run([&](int) {
      for (size_t job; (job = next++) < genomes.size() * k;) {
        size_t g = job / k, j = job % k;
        out[g][j] = run_cost(genomes[g], j, errors[job]);
      }
    });
    for (const std::string& e : errors)
      if (!e.empty()) throw Error(e);
    return out;
  }

  ControllerSpec with_genome(const std::vector<double>& x) const {
    ControllerSpec s = spec_;
    for (size_t n = 0; n < genes_.size(); ++n) s = s.with_parameter(params_[genes_[n]].name, x[n]);
    return s;
  }

 private:
  uint64_t seed_of(size_t j) const {
    // Fresh spawns and controller draws every generation; the same for every genome.
    return mix_seed(mix_seed(config_.seed, 0x6e6e + uint64_t(draws_.generation)), uint64_t(j));
  }

  double run_cost(const std::vector<double>& x, size_t j, std::string& error) const {
    const World& w = worlds_[draws_.environments[j]];
    ControllerSpec s = with_genome(x);
    RunContext context = config_.limits;
    context.log =
        fs::temp_directory_path() / ("autogdm-evolve-" + std::to_string(getpid()) + ".log");
    RunResult r = run_controller(s, w, config_.sim, spawns_[j], mix_seed(seed_of(j), 1), context);
    if (!r.ok) {
      error = "evolve: " + spec_.label + " failed on " + w.name + ": " + r.failure;
      return 0;
    }
    double cost = 0;
    for (const AgentResult& a : r.agents)
      cost += a.avg_distance + (a.crashed ? config_.collision_penalty : 0);
    return cost / double(std::max<size_t>(1, r.agents.size()));
  }

  const EvolveConfig& config_;
  std::vector<World> worlds_;
  ControllerSpec spec_;
  std::vector<ParamSpec> params_;
  std::vector<size_t> genes_;
  ThreadPool pool_;
  Draws draws_;
  std::vector<std::vector<Spawn>> spawns_;
};

// pagmo's user-defined problem: the mean cost of a genome over the current draws.
struct GenomeProblem {
  std::shared_ptr<Evaluator> evaluator;
  std::vector<double> lower, upper;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    std::vector<double> c = evaluator->costs({x})[0];
    return {std::accumulate(c.begin(), c.end(), 0.0) / double(std::max<size_t>(1, c.size()))};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {lower, upper};
  }
  std::string get_name() const { return "autogdm controller parameters"; }
};

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n == 0 ? 0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

fs::path sibling(const fs::path& out, const std::string& suffix) {
  return out.parent_path() / (out.stem().string() + suffix);
}

// Cost per generation, best and median (the paper's Fig. 6).
void plot_history(const fs::path& path, const std::vector<GenerationRecord>& h) {
  int w = 720, ht = 420, left = 70, right = 20, top = 40, bottom = 50;
  cv::Mat img(ht, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const GenerationRecord& r : h) lo = std::min(lo, r.best), hi = std::max(hi, r.median);
  if (!(hi > lo)) hi = lo + 1;
  double pad = 0.05 * (hi - lo);
  lo -= pad, hi += pad;
  int n = std::max<int>(1, int(h.size()) - 1);
  auto px = [&](size_t g) { return left + int(double(g) / n * (w - left - right)); };
  auto py = [&](double c) { return top + int((hi - c) / (hi - lo) * (ht - top - bottom)); };
  cv::rectangle(img, {left, top}, {w - right, ht - bottom}, cv::Scalar(0, 0, 0), 1);
  for (int t = 0; t <= 4; ++t) {
    double c = lo + (hi - lo) * t / 4;
    cv::putText(img, format_significant(c, 3), {6, py(c) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    size_t g = size_t(std::lround(double(n) * t / 4));
    cv::putText(img, std::to_string(g + 1), {px(g) - 8, ht - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (size_t g = 1; g < h.size(); ++g) {
    cv::line(img, {px(g - 1), py(h[g - 1].median)}, {px(g), py(h[g].median)},
             cv::Scalar(200, 120, 40), 2, cv::LINE_AA);
    cv::line(img, {px(g - 1), py(h[g - 1].best)}, {px(g), py(h[g].best)}, cv::Scalar(40, 40, 220),
             2, cv::LINE_AA);
  }
  cv::putText(img, "cost per generation: best (red), population median (blue)", {left, 24},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "generation", {w / 2 - 40, ht - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  write_png(path, img);
}

// Histogram of the final doping probabilities (the paper's Fig. 16).
void plot_doping(const fs::path& path, const std::vector<double>& p) {
  int bins = 20, w = 620, ht = 360, left = 50, bottom = 50, top = 40;
  double hi = *std::max_element(p.begin(), p.end()), lo = *std::min_element(p.begin(), p.end());
  if (!(hi > lo)) hi = lo + 1e-9 + lo * 0.1, lo = std::max(0.0, lo - lo * 0.1);
  std::vector<int> count(size_t(bins), 0);
  for (double x : p) count[size_t(std::min(bins - 1, int((x - lo) / (hi - lo) * bins)))]++;
  int most = *std::max_element(count.begin(), count.end());
  cv::Mat img(ht, w, CV_8UC3, cv::Scalar(255, 255, 255));
  int bw = (w - left - 20) / bins;
  for (int b = 0; b < bins; ++b) {
    int hgt = most ? count[size_t(b)] * (ht - top - bottom) / most : 0;
    cv::rectangle(img, {left + b * bw, ht - bottom - hgt}, {left + (b + 1) * bw - 2, ht - bottom},
                  cv::Scalar(200, 120, 40), cv::FILLED);
  }
  cv::line(img, {left, ht - bottom}, {w - 20, ht - bottom}, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, format_significant(lo, 3), {left - 10, ht - bottom + 18},
              cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, format_significant(hi, 3), {w - 70, ht - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX,
              0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, std::to_string(most), {10, top + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img,
              "environments per doping probability P(i), " + std::to_string(p.size()) + " in all",
              {left, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  write_png(path, img);
}

Json checkpoint_json(const Json& options, int generation, const pagmo::population& pop,
                     const std::vector<std::vector<double>>& doping_history,
                     const std::vector<GenerationRecord>& history) {
  Json x = Json::array(), f = Json::array();
  for (size_t i = 0; i < pop.size(); ++i) {
    x.push_back(pop.get_x()[i]);
    f.push_back(pop.get_f()[i][0]);
  }
  Json h = Json::array();
  for (const GenerationRecord& r : history)
    h.push_back({{"generation", r.generation},
                 {"best", r.best},
                 {"median", r.median},
                 {"mean", r.mean},
                 {"worst", r.worst},
                 {"environments", r.environments},
                 {"wall_seconds", r.wall_seconds}});
  return {{"format", "autogdm.evolve-checkpoint"}, {"version", 1},      {"options", options},
          {"generations_done", generation},        {"population_x", x}, {"population_f", f},
          {"doping_history", doping_history},      {"history", h}};
}

}  // namespace

EvolveResult evolve(const EvolveConfig& config) {
  auto started = std::chrono::steady_clock::now();
  ControllerSpec spec = parse_controller_spec(config.controller);
  if (!spec.can_set_parameters()) {
    throw Error("--controller " + config.controller + ": " + spec.kind() +
                ": controllers declare no parameters; evolve built-ins or lib: plug-ins "
                "whose parameters_json lists their parameters and ranges");
  }
  const std::vector<ParamSpec> params = spec.parameters();
  std::vector<size_t> genes;
  for (size_t n = 0; n < params.size(); ++n)
    if (params[n].evolve && params[n].max > params[n].min) genes.push_back(n);
  if (genes.empty())
    throw Error("--controller " + config.controller +
                ": declares no parameter with a range to evolve");
  if (config.population < 2 || config.generations < 1 || config.environments < 1)
    throw Error("--population must be at least 2, --generations and --environments at least 1");

  EvolveResult result;
  std::vector<double> lower, upper;
  for (size_t n : genes) {
    result.genes.push_back(params[n].name);
    lower.push_back(params[n].min);
    upper.push_back(params[n].max);
  }
  std::vector<fs::path> paths = find_environments(config.dataset);
  std::vector<World> worlds;
  for (const fs::path& p : paths) {
    worlds.push_back(load_world(p, config.world));
    result.environments.push_back(worlds.back().name);
  }
  std::vector<std::string> sha;
  for (const World& w : worlds) sha.push_back(w.gas_sha256);
  auto evaluator = std::make_shared<Evaluator>(config, std::move(worlds), spec, genes);

  pagmo::problem problem{GenomeProblem{evaluator, lower, upper}};
  pagmo::population pop(problem, 0u, unsigned(mix_seed(config.seed, 0x9090) & 0xffffffffu));
  std::vector<std::vector<double>> doping_history(paths.size());
  int start = 0;
  fs::path checkpoint = sibling(config.out, ".checkpoint.json");
  if (fs::exists(checkpoint)) {
    Json c = read_json_file(checkpoint);
    // Everything but the number of generations must match: a run may be extended.
    Json recorded = c.value("options", Json::object()), wanted = config.options;
    recorded.erase("generations");
    wanted.erase("generations");
    if (c.value("format", "") != "autogdm.evolve-checkpoint" || recorded != wanted) {
      throw Error(checkpoint.string() +
                  ": a checkpoint of a run with other options (or another tool); remove it to "
                  "start over, or rerun that run's command to resume it");
    }
    start = c["generations_done"].get<int>();
    if (start > config.generations) {
      throw Error(checkpoint.string() + ": already " + std::to_string(start) +
                  " generations, more than --generations " + std::to_string(config.generations));
    }
    for (size_t i = 0; i < c["population_x"].size(); ++i)
      pop.push_back(c["population_x"][i].get<std::vector<double>>(),
                    {c["population_f"][i].get<double>()});
    doping_history = c["doping_history"].get<std::vector<std::vector<double>>>();
    for (const Json& r : c["history"]) {
      GenerationRecord g;
      g.generation = r["generation"];
      g.best = r["best"];
      g.median = r["median"];
      g.mean = r["mean"];
      g.worst = r["worst"];
      g.environments = r["environments"].get<std::vector<size_t>>();
      g.wall_seconds = r["wall_seconds"];
      result.history.push_back(g);
    }
    result.resumed = true;
    result.resumed_at = start;
    if (!config.quiet)
      std::cerr << "evolve: resuming after generation " << start << " from " << checkpoint.string()
                << '\n';
  } else {
    // A random initial population, uniform within the ranges; its costs come with generation 1.
    Rng rng(mix_seed(config.seed, 0x1417));
    for (int i = 0; i < config.population; ++i) {
      std::vector<double> x(genes.size());
      for (size_t n = 0; n < x.size(); ++n) x[n] = rng.uniform(lower[n], upper[n]);
      pop.push_back(x, {0.0});
    }
  }

  for (int g = start; g < config.generations; ++g) {
    auto t0 = std::chrono::steady_clock::now();
    std::vector<double> p = config.doping
                                ? doping_probabilities(doping_history)
                                : std::vector<double>(paths.size(), 1.0 / double(paths.size()));
    Rng draw_rng(mix_seed(config.seed, 0xd4a5 + uint64_t(g)));
    evaluator->set_draws({g, draw_environments(p, size_t(config.environments), draw_rng)});
    const std::vector<size_t>& drawn = evaluator->draws().environments;
    // Every genome of the population on this generation's draws.
    std::vector<std::vector<double>> xs(pop.get_x().begin(), pop.get_x().end());
    std::vector<std::vector<double>> costs = evaluator->costs(xs);
    for (size_t i = 0; i < xs.size(); ++i) {
      double mean =
          std::accumulate(costs[i].begin(), costs[i].end(), 0.0) / double(costs[i].size());
      pop.set_xf(i, xs[i], {mean});
    }
    for (size_t j = 0; j < drawn.size(); ++j) {
      std::vector<double> column;
      for (const auto& row : costs) column.push_back(row[j]);
      doping_history[drawn[j]].push_back(median_of(column));
    }
    pagmo::sga algorithm(1u, config.crossover, 1., config.mutation, config.mutation_index,
                         unsigned(config.tournament), "exponential", "polynomial", "tournament",
                         unsigned(mix_seed(config.seed, 0x5ea + uint64_t(g)) & 0xffffffffu));
    pop = algorithm.evolve(pop);

    GenerationRecord record;
    record.generation = g + 1;
    std::vector<double> f;
    for (const auto& v : pop.get_f()) f.push_back(v[0]);
    record.best = *std::min_element(f.begin(), f.end());
    record.worst = *std::max_element(f.begin(), f.end());
    record.median = median_of(f);
    record.mean = std::accumulate(f.begin(), f.end(), 0.0) / double(f.size());
    record.environments = drawn;
    record.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.history.push_back(record);
    fs::create_directories(fs::absolute(config.out).parent_path());
    write_json_file(checkpoint,
                    checkpoint_json(config.options, g + 1, pop, doping_history, result.history));
    if (!config.quiet) {
      double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      double per = elapsed / double(g + 1 - start);
      std::cerr << "evolve: generation " << g + 1 << "/" << config.generations << ", best cost "
                << format_significant(record.best, 4) << ", median "
                << format_significant(record.median, 4) << ", "
                << format_significant(record.wall_seconds, 3) << " s, ETA "
                << format_duration(per * (config.generations - g - 1)) << '\n';
    }
  }

  size_t best = pop.best_idx();
  result.best = pop.get_x()[best];
  result.best_cost = pop.get_f()[best][0];
  result.doping = config.doping ? doping_probabilities(doping_history)
                                : std::vector<double>(paths.size(), 1.0 / double(paths.size()));

  // Outputs: the parameters with provenance, the cost history, the doping probabilities.
  ControllerSpec tuned = evaluator->with_genome(result.best);
  Json parameters = tuned.parameter_values();
  Json envs = Json::array();
  for (size_t i = 0; i < paths.size(); ++i)
    envs.push_back({{"name", result.environments[i]},
                    {"gas_sha256", sha[i]},
                    {"doping_probability", result.doping[i]}});
  Json out = {{"controller", spec.name()},
              {"parameters", parameters},
              {"genes", result.genes},
              {"cost", result.best_cost},
              {"provenance",
               {{"tool", "autogdm evolve"},
                {"version", kAutogdmVersion},
                {"options", config.options},
                {"algorithm",
                 "pagmo sga: tournament selection, exponential crossover, polynomial mutation, "
                 "elitist reinsertion; the population re-evaluated on each generation's draws"},
                {"environments", envs}}}};
  write_json_file(config.out, out);
  std::ostringstream csv;
  csv << "generation,best_cost,median_cost,mean_cost,worst_cost,wall_seconds,environments\n";
  for (const GenerationRecord& r : result.history) {
    std::string names;
    for (size_t e : r.environments) {
      if (!names.empty()) names += ' ';
      names += result.environments[e];
    }
    csv << r.generation << ',' << format_number(r.best) << ',' << format_number(r.median) << ','
        << format_number(r.mean) << ',' << format_number(r.worst) << ','
        << format_significant(r.wall_seconds, 4) << ',' << names << '\n';
  }
  write_file_atomic(sibling(config.out, "-history.csv"), csv.str());
  plot_history(sibling(config.out, "-history.png"), result.history);
  std::ostringstream dcsv;
  dcsv << "environment,doping_probability,times_drawn,last_medians\n";
  for (size_t i = 0; i < paths.size(); ++i) {
    std::string last;
    const auto& h = doping_history[i];
    for (size_t k = h.size() > 3 ? h.size() - 3 : 0; k < h.size(); ++k) {
      if (!last.empty()) last += ' ';
      last += format_number(h[k]);
    }
    dcsv << result.environments[i] << ',' << format_number(result.doping[i]) << ',' << h.size()
         << ',' << last << '\n';
  }
  write_file_atomic(sibling(config.out, "-doping.csv"), dcsv.str());
  plot_doping(sibling(config.out, "-doping.png"), result.doping);
  return result;
}

}  // namespace autogdm
