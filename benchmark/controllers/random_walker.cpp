// Random walker: the baseline of GSL-Bench (Erwin et al., "GSL-Bench: high fidelity gas source
// localization benchmarking tool", ICRA 2024): straight flights in random directions, a new one
// on meeting an obstacle or at random times; it ignores the gas.
#include <cmath>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

class RandomWalker : public Controller {
 public:
  explicit RandomWalker(const Params& p) : clearance_(p["clearance"]), mean_leg_(p["mean_leg_s"]) {}

  void begin(const RunInfo& info) override {
    speed_ = info.speed;
    dt_ = info.dt;
    agents_.clear();
    for (int a = 0; a < info.agents; ++a)
      agents_.push_back({Rng(mix_seed(info.seed, uint64_t(a))), {}});
  }

  void step(std::span<const Observation> obs, std::span<Command> out) override {
    for (size_t a = 0; a < obs.size(); ++a) {
      const Observation& ob = obs[a];
      if (ob.crashed) continue;
      Agent& s = agents_[a];
      bool blocked = norm(s.direction) == 0 || free_range(ob, s.direction) < clearance_;
      // Legs end at random: a Poisson process with the mean leg time.
      bool timeout = s.rng.uniform() < dt_ / std::max(mean_leg_, dt_);
      if (blocked || timeout) s.direction = random_free_direction(ob, s.rng, clearance_ + 0.3);
      out[a].velocity = steer(ob, s.direction, speed_);
    }
  }

 private:
  struct Agent {
    Rng rng;
    Vec2 direction;
  };
  double clearance_, mean_leg_;
  double speed_ = 0.5, dt_ = 0.1;
  std::vector<Agent> agents_;
};

}  // namespace

BuiltinController random_walker_controller() {
  BuiltinController c;
  c.name = "random-walker";
  c.summary =
      "straight legs in random directions, a new one at obstacles or at random; ignores gas";
  c.source = "the random walker baseline of GSL-Bench (Erwin et al., ICRA 2024)";
  c.params = {{"clearance", 0.7, 0.2, 3, "laser reading that ends a leg, m"},
              {"mean_leg_s", 10, 1, 60, "mean leg duration, s"}};
  c.make = [](const Params& p) { return std::make_unique<RandomWalker>(p); };
  return c;
}

}  // namespace autogdm
