// Surge and cast: the silkworm moth's programme (Kanzaki, Sugi and Shibuya, "Self-generated
// zigzag turning of Bombyx mori males during pheromone-mediated upwind walking", Zoological
// Science 9, 1992), as a robot algorithm in Russell et al., RAS 2003: on each detection surge
// straight upwind, then cast across the wind in widening zig-zags; random walking until the first
// detection and after a cast runs out. It needs the anemometer; without one it only random-walks.
#include <cmath>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

struct Moth {
  Rng rng;
  Vec2 direction{};
  double detected = -1e9;
};

class SurgeCast : public PerAgentController<Moth> {
 public:
  explicit SurgeCast(const Params& p)
      : moth_{p["surge_s"], p["cast_leg_s"], int(p["cast_legs"]), p["threshold"]},
        clearance_(p["clearance"]) {}

 protected:
  Vec2 command(Moth& s, const Observation& ob) override {
    if (!moth_.heading(ob, s.detected, s.direction))
      wander(s.direction, ob, s.rng, clearance_, 0.01);
    return steer(ob, s.direction, speed());
  }

 private:
  SurgeCastProgramme moth_;
  double clearance_;
};

}  // namespace

std::vector<ParamSpec> surge_cast_programme_params() {
  return {{"surge_s", 2, 0, 10, "seconds of upwind surge after a detection"},
          {"cast_leg_s", 1, 0.1, 10, "duration of the first cast leg; leg n lasts n times it, s"},
          {"cast_legs", 6, 1, 20, "cast legs before giving up"},
          {"threshold", 1.0, 0, 100, "detection threshold (the gas reading)", false}};
}

BuiltinController surge_cast_controller() {
  BuiltinController c;
  c.name = "surge-cast";
  c.summary = "silkworm moth: surge upwind on each detection, then widening crosswind casts";
  c.source =
      "Kanzaki et al., Zoological Science 1992; as a robot algorithm, Russell et al., RAS 2003";
  c.params = surge_cast_programme_params();
  c.params.insert(c.params.begin() + 3,
                  {"clearance", 0.7, 0.2, 3, "laser reading that ends a random leg, m"});
  c.make = [](const Params& p) { return std::make_unique<SurgeCast>(p); };
  return c;
}

}  // namespace autogdm
