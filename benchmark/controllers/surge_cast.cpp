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
      : surge_(p["surge_s"]),
        cast_leg_(p["cast_leg_s"]),
        cast_legs_(int(p["cast_legs"])),
        clearance_(p["clearance"]),
        threshold_(p["threshold"]) {}

 protected:
  Vec2 command(Moth& s, const Observation& ob) override {
    Vec2 up = upwind(ob);
    if (ob.gas > threshold_ && norm(up) > 0) s.detected = ob.t;
    double since = ob.t - s.detected;
    // Leg n of the cast lasts (n + 1) * cast_leg seconds: the zig-zags widen.
    double cast_time = 0.5 * cast_legs_ * (cast_legs_ + 1) * cast_leg_;
    if (norm(up) > 0 && since < surge_) {
      s.direction = up;
    } else if (norm(up) > 0 && since < surge_ + cast_time) {
      double t = since - surge_;
      int leg = 0;
      while (t >= (leg + 1) * cast_leg_) t -= (leg + 1) * cast_leg_, ++leg;
      s.direction = rotate(up, (leg % 2 == 0 ? 1 : -1) * M_PI / 2);  // alternating crosswind legs
    } else {
      wander(s.direction, ob, s.rng, clearance_, 0.01);
    }
    return steer(ob, s.direction, speed());
  }

 private:
  double surge_, cast_leg_;
  int cast_legs_;
  double clearance_, threshold_;
};

}  // namespace

BuiltinController surge_cast_controller() {
  BuiltinController c;
  c.name = "surge-cast";
  c.summary = "silkworm moth: surge upwind on each detection, then widening crosswind casts";
  c.source =
      "Kanzaki et al., Zoological Science 1992; as a robot algorithm, Russell et al., RAS 2003";
  c.params = {
      {"surge_s", 2, 0, 10, "seconds of upwind surge after a detection"},
      {"cast_leg_s", 1, 0.1, 10, "duration of the first cast leg; leg n lasts n times it, s"},
      {"cast_legs", 6, 1, 20, "cast legs before giving up"},
      {"clearance", 0.7, 0.2, 3, "laser reading that ends a random leg, m"},
      {"threshold", 1.0, 0, 100, "detection threshold, ppm", false}};
  c.make = [](const Params& p) { return std::make_unique<SurgeCast>(p); };
  return c;
}

}  // namespace autogdm
