#pragma once

#include <cmath>
#include <limits>

#include "../controller.hpp"
#include "autogdm/pipeline/random.hpp"

namespace autogdm {

// Steering pieces the built-in controllers share. All in the agent's body frame.

// The laser whose direction is closest to `dir`.
inline int nearest_laser(Vec2 dir) {
  double angle = std::atan2(dir.y, dir.x);
  int k = int(std::lround(angle / (M_PI / 2)));
  return ((k % 4) + 4) % 4;
}

// Repulsion from lasers reading under `range` and from neighbours closer than `gap`, growing
// linearly with how far inside they are (the first two terms of Sniffy Bug's Eq. 5).
inline Vec2 repulsion(const Observation& ob, double range, double k_laser, double gap,
                      double k_agents) {
  Vec2 push;
  for (int k = 0; k < 4; ++k) {
    if (ob.laser[k] < range) push -= laser_direction(k) * (k_laser * (range - ob.laser[k]));
  }
  for (const Neighbour& n : ob.neighbours) {
    Vec2 away = ob.position - n.position;
    double d = norm(away);
    if (d < gap && d > 1e-9) push += away * (k_agents * (gap - d) / d);
  }
  return push;
}

// Heads for `dir` at `speed`, pushed away from close walls and agents; the result has length
// speed (Eq. 6), so the agent never hovers in place.
inline Vec2 steer(const Observation& ob, Vec2 dir, double speed, double wall_range = 0.6,
                  double agent_gap = 1.0) {
  Vec2 a = with_length(dir, speed) + repulsion(ob, wall_range, 5.0, agent_gap, 5.0);
  return with_length(a, speed);
}

// The laser reading in direction `dir` (of the nearest laser).
inline double free_range(const Observation& ob, Vec2 dir) {
  return ob.laser[nearest_laser(dir)];
}

// A random unit direction whose nearest laser sees at least `clearance`, trying a few; if none
// does, the direction of the longest laser.
inline Vec2 random_free_direction(const Observation& ob, Rng& rng, double clearance) {
  for (int tries = 0; tries < 12; ++tries) {
    double a = rng.uniform(0, 2 * M_PI);
    Vec2 d{std::cos(a), std::sin(a)};
    if (free_range(ob, d) >= clearance) return d;
  }
  int best = 0;
  for (int k = 1; k < 4; ++k)
    if (ob.laser[k] > ob.laser[best]) best = k;
  return laser_direction(best);
}

// Keeps a random walk going: a new random free direction when there is none yet, when the laser
// ahead reads under `clearance`, or at random with probability `turn_probability` per step.
inline void wander(Vec2& direction, const Observation& ob, Rng& rng, double clearance,
                   double turn_probability) {
  if (norm(direction) == 0 || free_range(ob, direction) < clearance ||
      rng.uniform() < turn_probability)
    direction = random_free_direction(ob, rng, clearance + 0.3);
}

// A controller whose agents act on their own observations: one State per agent (an aggregate whose
// first member is its Rng, seeded from the run's seed and the agent), commands from command().
template <class State>
class PerAgentController : public Controller {
 public:
  void begin(const RunInfo& info) override {
    info_ = info;
    states_.clear();
    for (int a = 0; a < info.agents; ++a) {
      states_.push_back(State{Rng(mix_seed(info.seed, uint64_t(a)))});
      started(states_.back());
    }
  }
  void step(std::span<const Observation> obs, std::span<Command> out) override {
    for (size_t a = 0; a < obs.size(); ++a)
      if (!obs[a].crashed) out[a].velocity = command(states_[a], obs[a]);
  }

 protected:
  virtual void started(State&) {}
  virtual Vec2 command(State& state, const Observation& ob) = 0;
  double speed() const { return info_.speed; }
  const RunInfo& info() const { return info_; }

 private:
  RunInfo info_;
  std::vector<State> states_;
};

// What a PSO-style agent remembers of the readings: the best one it made itself and where, and the
// best above the detection threshold that anyone in the swarm reported and where (own frame).
struct BestReadings {
  double own = -std::numeric_limits<double>::infinity();
  double swarm = -std::numeric_limits<double>::infinity();
  Vec2 own_position{}, swarm_position{};

  // Takes this step's own and neighbours' readings; true when the swarm's best improved.
  bool update(const Observation& ob, double threshold) {
    if (ob.gas > own) {
      own = ob.gas;
      own_position = ob.position;
    }
    bool improved = false;
    auto consider = [&](double gas, Vec2 where) {
      if (gas > threshold && gas > swarm) {
        swarm = gas;
        swarm_position = where;
        improved = true;
      }
    };
    consider(ob.gas, ob.position);
    for (const Neighbour& n : ob.neighbours) consider(n.gas, n.position);
    return improved;
  }
};

// Wind unit vector pointing upwind (body frame), or zero without a usable reading.
inline Vec2 upwind(const Observation& ob) {
  if (!ob.has_wind || norm(ob.wind) < 1e-3) return {};
  return with_length(ob.wind, -1.0);
}

// The silkworm moth's programme (surge-cast, surge-map): on each reading above `threshold` (with
// a wind reading) surge upwind for `surge_s`, then cast across the wind in `cast_legs` alternating
// legs, leg n lasting (n + 1) * cast_leg_s so the zig-zags widen.
struct SurgeCastProgramme {
  double surge_s = 2, cast_leg_s = 1;
  int cast_legs = 6;
  double threshold = 1;

  // Notes a detection at this step (into `detected`, the time of the last one) and gives the
  // heading while a surge or a cast is under way; false when neither is (or there is no wind).
  bool heading(const Observation& ob, double& detected, Vec2& direction) const {
    Vec2 up = upwind(ob);
    if (norm(up) == 0) return false;
    if (ob.gas > threshold) detected = ob.t;
    double since = ob.t - detected;
    if (since < surge_s) {
      direction = up;
      return true;
    }
    double cast_time = 0.5 * cast_legs * (cast_legs + 1) * cast_leg_s;
    if (since >= surge_s + cast_time) return false;
    double t = since - surge_s;
    int leg = 0;
    while (t >= (leg + 1) * cast_leg_s) t -= (leg + 1) * cast_leg_s, ++leg;
    direction = rotate(up, (leg % 2 == 0 ? 1 : -1) * M_PI / 2);  // alternating crosswind legs
    return true;
  }
};

}  // namespace autogdm
