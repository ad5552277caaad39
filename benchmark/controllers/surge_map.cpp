// Surge-cast with a map: the silkworm moth's programme as the surge-cast built-in flies it
// (Kanzaki et al., Zoological Science 1992; Russell et al., RAS 2003), plus two grids an agent
// can keep from its own odometry, lasers and radio:
//  - the cells its lasers have hit (0.1 m). Each axis then reads the nearer of its laser and the
//    remembered cells within `band` of its line. Four rays cannot see a corner the path passes
//    close by (the side ray meets the face only once the agent is level with it, often closer
//    than the crash distance); cells seen earlier from elsewhere can. Steering is surge-cast's
//    (repulsion, full speed) on these readings;
//  - the cells (1 m) it and its neighbours have been in. Before the first detection, and when a
//    cast runs out, its random walk prefers the unknown: each new leg takes, of `candidates`
//    random free directions, the one whose next `look` metres cross the fewest visited cells
//    (a frontier-seeking random walk, as in coverage exploration: Yamauchi, "A frontier-based
//    approach for autonomous exploration", CIRA 1997). In clutter the plume is found by covering
//    the room: on `hard` fewer than half of surge-cast's agents ever read gas above the
//    threshold, and most runs in which one does succeed.
// It needs the anemometer for surge and cast; without one it only explores.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

// A square grid of flags over the agent's odometry frame (origin at its start).
class CellGrid {
 public:
  explicit CellGrid(double cell) : cell_(cell) {}
  void reset(double half_extent) {
    n_ = long(std::ceil(2 * half_extent / cell_)) + 1;
    origin_ = -half_extent;
    flags_.assign(size_t(n_ * n_), 0);
  }
  void mark(Vec2 p) {
    if (long i = index(p); i >= 0) flags_[size_t(i)] = 1;
  }
  bool marked(Vec2 p) const {
    long i = index(p);
    return i >= 0 && flags_[size_t(i)] != 0;
  }
  // Distance from p along the unit axis `dir` to the first marked cell within `half_width` of
  // that line, looking up to `reach`; `reach` when there is none.
  double clearance(Vec2 p, Vec2 dir, double half_width, double reach) const {
    Vec2 across{-dir.y, dir.x};
    const double step = cell_ / 2;
    int sides = int(std::floor(half_width / step + 1e-9));
    for (double along = step; along < reach; along += step)
      for (int k = -sides; k <= sides; ++k)
        if (marked(p + dir * along + across * (k * step))) return along - step;
    return reach;
  }

 private:
  long index(Vec2 p) const {
    long i = long(std::floor((p.x - origin_) / cell_));
    long j = long(std::floor((p.y - origin_) / cell_));
    if (i < 0 || j < 0 || i >= n_ || j >= n_) return -1;
    return j * n_ + i;
  }
  double cell_;
  long n_ = 0;
  double origin_ = 0;
  std::vector<uint8_t> flags_;
};

struct Mapper {
  Rng rng;
  Vec2 direction{};
  double detected = -1e9;
  CellGrid hits{0.1};   // cells the lasers hit
  CellGrid visited{1};  // cells it and its neighbours have been in
};

class SurgeMap : public PerAgentController<Mapper> {
 public:
  explicit SurgeMap(const Params& p)
      : moth_{p["surge_s"], p["cast_leg_s"], int(p["cast_legs"]), p["threshold"]},
        clearance_(p["clearance"]),
        band_(p["band"]),
        turn_(p["turn_probability"]),
        candidates_(int(p["candidates"])),
        look_(p["look"]) {}

 protected:
  void started(Mapper& s) override {
    // Odometry starts inside the arena, so it stays within twice its half size.
    double half = 2 * std::max(info().arena_half_size.x, info().arena_half_size.y) + 1;
    s.hits.reset(half);
    s.visited.reset(half);
  }

  Vec2 command(Mapper& s, const Observation& raw) override {
    for (int k = 0; k < 4; ++k)
      if (raw.laser[k] < 0.999 * info().laser_range)
        s.hits.mark(raw.position + laser_direction(k) * raw.laser[k]);
    s.visited.mark(raw.position);
    for (const Neighbour& n : raw.neighbours) s.visited.mark(n.position);
    Observation& ob = merged_;  // (kept between steps: no allocation for the neighbour list)
    ob = raw;
    for (int k = 0; k < 4; ++k) {
      // A remembered hit was marked where the laser's reading ended, so its clearance compares
      // with the readings as they are, whatever the simulator's laser rule.
      double remembered = s.hits.clearance(raw.position, laser_direction(k), band_, kReach);
      ob.laser[k] = std::min(raw.laser[k], remembered);
    }

    if (!moth_.heading(ob, s.detected, s.direction)) explore(s, ob);  // surge-cast's programme
    return steer(ob, s.direction, speed());
  }

 private:
  // A new leg when there is none, when the way ahead closes or at random (turn_probability per
  // step): of `candidates` random free directions, the one crossing the fewest visited cells
  // over its next `look` metres (ties: the longer free range).
  void explore(Mapper& s, const Observation& ob) {
    if (norm(s.direction) > 0 && free_range(ob, s.direction) >= clearance_ &&
        s.rng.uniform() >= turn_)
      return;
    double best = -1;
    for (int c = 0; c < candidates_; ++c) {
      Vec2 d = random_free_direction(ob, s.rng, clearance_ + 0.3);
      double fresh = 1e-3 * std::min(free_range(ob, d), look_);
      for (double r = 1; r <= look_; r += 0.5)
        fresh += s.visited.marked(ob.position + d * r) ? 0 : 1;
      if (fresh > best) best = fresh, s.direction = d;
    }
  }

  static constexpr double kReach = 1.5;  // how far the hit grid is read along an axis, m
  SurgeCastProgramme moth_;
  double clearance_, band_, turn_;
  int candidates_;
  double look_;
  Observation merged_;  // this step's observation with the remembered walls in its lasers
};

}  // namespace

BuiltinController surge_map_controller() {
  BuiltinController c;
  c.name = "surge-map";
  c.summary =
      "surge-cast that remembers laser hits (to steer clear of corners) and where the swarm has "
      "been (to explore the unknown)";
  c.source =
      "surge-cast: Kanzaki et al. 1992, Russell et al. RAS 2003; frontier-seeking exploration: "
      "Yamauchi, CIRA 1997";
  c.tuned_on =
      "suite hard version 1's dev split: designed, and its parameters chosen, on env-0000 .. "
      "env-0006 of its 20 environments (docs/benchmark.md)";
  c.params = surge_cast_programme_params();
  c.params.insert(
      c.params.end(),
      {{"clearance", 0.7, 0.2, 3, "reading that ends an exploration leg, m"},
       {"band", 0.1, 0, 0.5, "half width of the strip along an axis read from the hit grid, m"},
       {"turn_probability", 0.01, 0, 0.2, "chance per step of a new exploration leg"},
       {"candidates", 10, 1, 50, "directions compared for a new exploration leg"},
       {"look", 8, 1, 20, "how far ahead a candidate's visited cells are counted, m"}});
  c.make = [](const Params& p) { return std::make_unique<SurgeMap>(p); };
  return c;
}

}  // namespace autogdm
