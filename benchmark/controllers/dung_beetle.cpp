// Dung beetle: the zig-zag of Russell et al., "A comparison of reactive robot chemotaxis
// algorithms", RAS 2003 (also in GSL-Bench): inside the plume, fly across the wind at an angle
// upwind; on leaving it (the reading falls under the threshold), turn to the other side. Random
// walking until the first detection and after losing the plume for long. It needs the anemometer;
// without one it only random-walks.
#include <cmath>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

struct Beetle {
  Rng rng;
  Vec2 direction{};
  double side = 1;
  double last_seen = -1e9;
  bool tracking = false, was_in_plume = false;
};

class DungBeetle : public PerAgentController<Beetle> {
 public:
  explicit DungBeetle(const Params& p)
      : angle_(p["zigzag_deg"] * M_PI / 180),
        lost_time_(p["lost_s"]),
        clearance_(p["clearance"]),
        threshold_(p["threshold"]) {}

 protected:
  Vec2 command(Beetle& s, const Observation& ob) override {
    bool in_plume = ob.gas > threshold_;
    Vec2 up = upwind(ob);
    if (in_plume) {
      s.last_seen = ob.t;
      s.tracking = true;
    }
    if (s.tracking && ob.t - s.last_seen > lost_time_) s.tracking = false;
    if (s.tracking && norm(up) > 0) {
      if (s.was_in_plume && !in_plume) s.side = -s.side;  // left the plume: zig the other way
      s.direction = rotate(up, s.side * angle_);
    } else {
      wander(s.direction, ob, s.rng, clearance_, 0.01);
    }
    s.was_in_plume = in_plume;
    return steer(ob, s.direction, speed());
  }

 private:
  double angle_, lost_time_, clearance_, threshold_;
};

}  // namespace

BuiltinController dung_beetle_controller() {
  BuiltinController c;
  c.name = "dung-beetle";
  c.summary = "zig-zag upwind across the plume, turning at its edges (needs the anemometer)";
  c.source = "Russell et al., A comparison of reactive robot chemotaxis algorithms, RAS 2003";
  c.params = {{"zigzag_deg", 60, 0, 90, "angle of the zig-zag legs from upwind, degrees"},
              {"lost_s", 10, 1, 60, "seconds without gas before the plume counts as lost"},
              {"clearance", 0.7, 0.2, 3, "laser reading that ends a random leg, m"},
              {"threshold", 1.0, 0, 100, "detection threshold, ppm", false}};
  c.make = [](const Params& p) { return std::make_unique<DungBeetle>(p); };
  return c;
}

}  // namespace autogdm
