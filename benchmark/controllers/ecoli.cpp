// E. coli: the biased random walk (run and tumble) of bacterial chemotaxis as used for robots by
// Russell, Bab-Hadiashar, Shepherd and Wallace, "A comparison of reactive robot chemotaxis
// algorithms", Robotics and Autonomous Systems 45 (2003), and in GSL-Bench: keep going while the
// reading rises, tumble to a random new direction when it does not.
#include <cmath>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

struct Bacterium {
  Rng rng;
  Vec2 direction{};
  double run_start = 0;
  double last_reading = 0;
};

class Ecoli : public PerAgentController<Bacterium> {
 public:
  explicit Ecoli(const Params& p)
      : run_time_(p["run_time_s"]),
        max_tumble_(p["max_tumble_deg"] * M_PI / 180),
        clearance_(p["clearance"]),
        threshold_(p["threshold"]) {}

 protected:
  Vec2 command(Bacterium& s, const Observation& ob) override {
    if (norm(s.direction) == 0) s.direction = random_free_direction(ob, s.rng, clearance_);
    if (ob.t - s.run_start >= run_time_) {
      if (!(ob.gas > threshold_ && ob.gas > s.last_reading)) {
        // Tumble: a bounded random turn, or any direction without gas.
        double spread = ob.gas > threshold_ ? max_tumble_ : M_PI;
        s.direction = rotate(s.direction, s.rng.uniform(-spread, spread));
      }
      s.last_reading = ob.gas;
      s.run_start = ob.t;
    }
    if (free_range(ob, s.direction) < clearance_) {
      s.direction = random_free_direction(ob, s.rng, clearance_ + 0.3);
      s.run_start = ob.t;
    }
    return steer(ob, s.direction, speed());
  }

 private:
  double run_time_, max_tumble_, clearance_, threshold_;
};

}  // namespace

BuiltinController ecoli_controller() {
  BuiltinController c;
  c.name = "ecoli";
  c.summary = "biased random walk: run while the reading rises, tumble when it does not";
  c.source = "Russell et al., A comparison of reactive robot chemotaxis algorithms, RAS 2003";
  c.params = {{"run_time_s", 2, 0.2, 20, "seconds between comparisons of readings"},
              {"max_tumble_deg", 90, 0, 180, "largest turn of a tumble inside the plume, degrees"},
              {"clearance", 0.7, 0.2, 3, "laser reading that forces a tumble, m"},
              {"threshold", 1.0, 0, 100, "detection threshold, ppm", false}};
  c.make = [](const Params& p) { return std::make_unique<Ecoli>(p); };
  return c;
}

}  // namespace autogdm
