// Particle swarm optimisation for odour source localisation (Jatmiko, Sekiyama and Fukuda, "A
// PSO-based mobile robot for odor source localization in dynamic advection-diffusion with
// obstacles environment", IEEE Computational Intelligence Magazine 2(2), 2007; one of GSL-Bench's
// baselines): each agent's waypoint is its position plus a PSO velocity pulled towards its own and
// the swarm's best readings; waypoints are tracked straight, with repulsion from walls and agents.
#include <cmath>
#include <limits>

#include "builtin.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

struct Particle {
  Rng rng;
  Vec2 velocity{}, goal{};
  double waypoint_time = 0;
  BestReadings best{};
};

class Pso : public PerAgentController<Particle> {
 public:
  explicit Pso(const Params& p)
      : w_(p["w"]),
        c1_(p["c1"]),
        c2_(p["c2"]),
        t_wp_(p["t_wp"]),
        d_wp_(p["d_wp"]),
        v_max_(p["v_max"]),
        k_laser_(p["k_laser"]),
        d_laser_(p["d_laser"]),
        k_swarm_(p["k_swarm"]),
        d_swarm_(p["d_swarm"]),
        threshold_(p["threshold"]) {}

 protected:
  void started(Particle& s) override {
    s.velocity = {s.rng.uniform(-1, 1) * v_max_, s.rng.uniform(-1, 1) * v_max_};
    s.goal = s.velocity;
  }

  Vec2 command(Particle& s, const Observation& ob) override {
    Vec2 x = ob.position;
    bool new_best = s.best.update(ob, threshold_);
    if (new_best || norm(s.goal - x) < d_wp_ || ob.t - s.waypoint_time > t_wp_) {
      if (s.best.swarm > threshold_) {
        // The two draws in a fixed order. As operands of + their order was the compiler's choice,
        // and GCC and Clang builds flew pso differently; this is the order GCC took (the social
        // term's draw first), so runs and every table made with a GCC build stay as they were.
        const double r2 = s.rng.uniform(), r1 = s.rng.uniform();
        s.velocity = w_ * s.velocity + c1_ * r1 * (s.best.own_position - x) +
                     c2_ * r2 * (s.best.swarm_position - x);
      } else {
        // No gas yet: inertia plus a random kick explores.
        s.velocity = w_ * s.velocity + Vec2{s.rng.uniform(-1, 1), s.rng.uniform(-1, 1)} * v_max_;
      }
      if (norm(s.velocity) > v_max_) s.velocity = with_length(s.velocity, v_max_);
      s.goal = x + s.velocity;
      s.waypoint_time = ob.t;
    }
    Vec2 a =
        with_length(s.goal - x, speed()) + repulsion(ob, d_laser_, k_laser_, d_swarm_, k_swarm_);
    return with_length(a, speed());
  }

 private:
  double w_, c1_, c2_, t_wp_, d_wp_, v_max_, k_laser_, d_laser_, k_swarm_, d_swarm_, threshold_;
};

}  // namespace

BuiltinController pso_controller() {
  BuiltinController c;
  c.name = "pso";
  c.summary = "PSO waypoints tracked straight with repulsion from walls and agents";
  c.source = "Jatmiko, Sekiyama, Fukuda, IEEE Computational Intelligence Magazine 2007";
  c.params = {{"w", 0.7, -5, 5, "inertia"},
              {"c1", 1.5, -5, 5, "pull towards the agent's own best position"},
              {"c2", 1.5, -5, 5, "pull towards the swarm's best position"},
              {"t_wp", 5, 0, 100, "seconds before a waypoint times out"},
              {"d_wp", 0.5, 0, 5, "distance at which a waypoint counts as reached, m"},
              {"v_max", 3, 0.1, 10, "largest PSO step, m"},
              {"k_laser", 5, 0, 20, "wall repulsion gain"},
              {"d_laser", 1.0, 0, 5, "laser reading below which walls repulse, m"},
              {"k_swarm", 10, 0, 20, "agent repulsion gain"},
              {"d_swarm", 1.0, 0, 5, "distance below which agents repulse, m"},
              {"threshold", 1.0, 0, 100, "detection threshold, ppm", false}};
  c.make = [](const Params& p) { return std::make_unique<Pso>(p); };
  return c;
}

}  // namespace autogdm
