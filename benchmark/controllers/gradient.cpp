// Gradient following across the swarm: each agent flies towards the neighbour with the highest
// reading when it beats its own, the simplest cooperative chemotaxis (the "follow the best
// neighbour" rule of Hayes, Martinoli and Goodman, "Distributed odor source localization", IEEE
// Sensors Journal 2(3), 2002, without their spiral surge). The agent with the best reading runs an
// E. coli walk; without gas everyone random-walks.
#include <cmath>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

struct Follower {
  Rng rng;
  Vec2 direction{};
  double run_start = 0, last_reading = 0;
};

class Gradient : public PerAgentController<Follower> {
 public:
  explicit Gradient(const Params& p)
      : margin_(p["margin"]),
        gap_(p["gap"]),
        run_time_(p["run_time_s"]),
        clearance_(p["clearance"]),
        threshold_(p["threshold"]) {}

 protected:
  Vec2 command(Follower& s, const Observation& ob) override {
    const Neighbour* best = nullptr;
    for (const Neighbour& n : ob.neighbours)
      if (n.gas > threshold_ && n.gas > ob.gas * (1 + margin_) && (!best || n.gas > best->gas))
        best = &n;
    if (best) {
      // Close up to `gap` and hold there.
      Vec2 to = best->position - ob.position;
      s.direction = with_length(to, 1.0);
      return norm(to) > gap_ ? steer(ob, to, speed(), 0.6, gap_)
                             : steer(ob, to * -1.0, 0.3 * speed(), 0.6, gap_);
    }
    if (norm(s.direction) == 0) s.direction = random_free_direction(ob, s.rng, clearance_);
    if (ob.t - s.run_start >= run_time_) {
      bool smelling = ob.gas > threshold_;
      if (!(smelling && ob.gas > s.last_reading))
        s.direction = rotate(s.direction, s.rng.uniform(-M_PI / 2, M_PI / 2) * (smelling ? 1 : 2));
      s.last_reading = ob.gas;
      s.run_start = ob.t;
    }
    if (free_range(ob, s.direction) < clearance_)
      s.direction = random_free_direction(ob, s.rng, clearance_ + 0.3);
    return steer(ob, s.direction, speed(), 0.6, gap_);
  }

 private:
  double margin_, gap_, run_time_, clearance_, threshold_;
};

}  // namespace

BuiltinController gradient_controller() {
  BuiltinController c;
  c.name = "gradient";
  c.summary = "fly to the neighbour with the best reading; the best one runs an E. coli walk";
  c.source =
      "Hayes, Martinoli, Goodman, Distributed odor source localization, IEEE Sensors J. 2002";
  c.params = {{"margin", 0.2, 0, 5, "how much better (relative) a neighbour's reading must be"},
              {"gap", 1.0, 0.5, 3, "distance kept from the neighbour followed, m"},
              {"run_time_s", 2, 0.2, 20, "seconds between comparisons of own readings"},
              {"clearance", 0.7, 0.2, 3, "laser reading that ends a leg, m"},
              {"threshold", 1.0, 0, 100, "detection threshold, ppm", false}};
  c.make = [](const Params& p) { return std::make_unique<Gradient>(p); };
  return c;
}

}  // namespace autogdm
