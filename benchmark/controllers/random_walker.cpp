// Random walker: the baseline of GSL-Bench (Erwin et al., "GSL-Bench: high fidelity gas source
// localization benchmarking tool", ICRA 2024): straight flights in random directions, a new one
// on meeting an obstacle or at random times; it ignores the gas.
#include <cmath>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

struct Walker {
  Rng rng;
  Vec2 direction{};
};

class RandomWalker : public PerAgentController<Walker> {
 public:
  explicit RandomWalker(const Params& p) : clearance_(p["clearance"]), mean_leg_(p["mean_leg_s"]) {}

 protected:
  Vec2 command(Walker& s, const Observation& ob) override {
    // Legs end at random: a Poisson process with the mean leg time.
    wander(s.direction, ob, s.rng, clearance_, info().dt / std::max(mean_leg_, info().dt));
    return steer(ob, s.direction, speed());
  }

 private:
  double clearance_, mean_leg_;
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
