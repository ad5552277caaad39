// Sniffy Bug as the paper's prose tells it (kept as sniffy-bug-prose; sniffy-bug follows the
// paper's code, sniffy_bug.cpp). Duisterhof, Li, Burgués, De Wagter, de Croon, "Sniffy Bug: a fully
// autonomous swarm of gas-seeking nano quadcopters in cluttered environments", IROS 2021 (section
// III-B, Eq. 2-6, Algorithm 1 of Appendix A, Table I). Waypoints from particle swarm optimisation,
// tracked by a bug algorithm with line following, wall following and attraction-repulsion swarming.
#include <cmath>
#include <limits>

#include "builtin.hpp"
#include "sniffy_bug_table.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

enum class Mode { kLine, kWall, kSwarm };

struct AgentState {
  Rng rng;
  Vec2 goal{}, velocity{};  // g and v of Eq. 2
  double waypoint_time = 0;
  BestReadings best{};
  Mode mode = Mode::kLine;
  Vec2 line_start{};
  int line_laser = -1;
  // Wall following (Algorithm 1).
  int desired_laser = 0, max_reached_laser = 0, local_laser = 0;
  bool search_clockwise = false, exited_green_zone = false;
  double init_distance = 0;
  Vec2 wall_line_start{};
};

class SniffyBug : public PerAgentController<AgentState> {
 public:
  explicit SniffyBug(const Params& p)
      : w_(p["w"]),
        phi_p_(p["phi_p"]),
        phi_g_(p["phi_g"]),
        w_explore_(p["w_explore"]),
        r_r_(p["r_r"]),
        t_wp_(p["t_wp"]),
        d_wp_(p["d_wp"]),
        d_laser_(p["d_laser"]),
        d_swarm_(p["d_swarm"]),
        d_line_(p["d_line"]),
        k_laser_(p["k_laser"]),
        k_swarm_(p["k_swarm"]),
        d_laser_repulse_(p["d_laser_repulse"]),
        r_range_(p["r_range"]),
        threshold_(p["threshold"]) {}

 protected:
  Vec2 command(AgentState& s, const Observation& ob) override { return step_agent(s, ob); }
  void started(AgentState& s) override {
    // g and v start random in a square of size r_range around the agent (section III-B1).
    s.goal = random_offset(s.rng, r_range_);
    s.velocity = random_offset(s.rng, r_range_);
  }

 private:
  static Vec2 random_offset(Rng& rng, double size) {
    return {rng.uniform(-0.5, 0.5) * size, rng.uniform(-0.5, 0.5) * size};
  }

  // Eq. 3 (exploring) and Eq. 4 (seeking), then Eq. 2.
  void new_waypoint(AgentState& s, const Observation& ob) {
    Vec2 x = ob.position;
    if (s.best.swarm < threshold_) {
      Vec2 r = x + random_offset(s.rng, r_range_);
      s.velocity = w_explore_ * (s.goal - x) + r_r_ * (r - x);
    } else {
      double alpha = s.rng.uniform(), beta = s.rng.uniform();
      s.velocity = w_ * (s.goal - x) + phi_p_ * alpha * (s.best.own_position - x) +
                   phi_g_ * beta * (s.best.swarm_position - x);
    }
    s.goal = x + s.velocity;
    s.waypoint_time = ob.t;
    enter_line(s, ob);
  }

  void enter_line(AgentState& s, const Observation& ob) {
    s.mode = Mode::kLine;
    s.line_start = ob.position;
    s.line_laser = -1;
  }

  bool agent_close(const Observation& ob) const {
    for (const Neighbour& n : ob.neighbours)
      if (norm(n.position - ob.position) < d_swarm_) return true;
    return false;
  }

  Vec2 step_agent(AgentState& s, const Observation& ob) {
    Vec2 x = ob.position;
    bool new_best = s.best.update(ob, threshold_);
    if (new_best || norm(s.goal - x) < d_wp_ || ob.t - s.waypoint_time > t_wp_) new_waypoint(s, ob);

    bool close = agent_close(ob);
    if (close) s.mode = Mode::kSwarm;
    if (s.mode == Mode::kSwarm && !close) enter_line(s, ob);
    if (s.mode == Mode::kSwarm) return swarm(s, ob);
    if (s.mode == Mode::kLine) {
      Vec2 v = line_following(s, ob);
      if (s.mode == Mode::kLine) return v;
    }
    return wall_following(s, ob);
  }

  // Eq. 5 and 6.
  Vec2 swarm(const AgentState& s, const Observation& ob) const {
    Vec2 a;
    for (const Neighbour& n : ob.neighbours) {
      Vec2 away = ob.position - n.position;
      double d = norm(away);
      if (d < d_swarm_ && d > 1e-9) a += away * (k_swarm_ * (d_swarm_ - d) / d);
    }
    for (int k = 0; k < 4; ++k) {
      if (ob.laser[k] < d_laser_repulse_)
        a += rotate({1, 0}, (k + 2) * M_PI / 2) * (k_laser_ * (d_laser_repulse_ - ob.laser[k]));
    }
    a += with_length(s.goal - ob.position, speed());
    return with_length(a, speed());
  }

  // Flies along the one of the two lasers around the goal direction that keeps the agent within
  // d_line of the line to the goal: it only moves where a laser looks, and only while both of
  // those lasers see free space (as the Sniffy Bug code in Swarmulator's gas-seeking controllers).
  Vec2 line_following(AgentState& s, const Observation& ob) {
    Vec2 x = ob.position, to_goal = s.goal - x;
    if (norm(to_goal) < 1e-9) return {};
    double angle = std::atan2(to_goal.y, to_goal.x);
    int lo = int(std::floor(angle / (M_PI / 2)));
    int a = ((lo % 4) + 4) % 4, b = (a + 1) % 4;
    Vec2 line = with_length(s.goal - s.line_start, 1.0);
    double offset = norm(line) > 0 ? cross(line, x - s.line_start) : 0.0;
    if (s.line_laser != a && s.line_laser != b) s.line_laser = nearest_laser(to_goal);
    if (std::abs(offset) > d_line_) {
      // Take the laser that brings the agent back towards the line.
      for (int k : {a, b}) {
        if (cross(line, laser_direction(k)) * offset < 0) s.line_laser = k;
      }
    }
    // Only fly towards the goal while both lasers around its direction see free space.
    if (ob.laser[a] < d_laser_ || ob.laser[b] < d_laser_) {
      enter_wall(s, ob);
      return {};
    }
    return laser_direction(s.line_laser) * speed();
  }

  void enter_wall(AgentState& s, const Observation& ob) {
    Vec2 to_goal = s.goal - ob.position;
    s.mode = Mode::kWall;
    s.desired_laser = nearest_laser(to_goal);
    // Search towards the side of the desired laser the waypoint lies on.
    s.search_clockwise = cross(laser_direction(s.desired_laser), to_goal) < 0;
    s.max_reached_laser = s.desired_laser;
    s.local_laser = s.desired_laser;
    s.exited_green_zone = false;
    s.init_distance = norm(to_goal);
    s.wall_line_start = ob.position;
  }

  // One pass of Algorithm 1's loop per control step.
  Vec2 wall_following(AgentState& s, const Observation& ob) {
    Vec2 x = ob.position;
    Vec2 line = with_length(s.goal - s.wall_line_start, 1.0);
    double off_line = std::abs(cross(line, x - s.wall_line_start));
    bool avoided = false;
    if (off_line > d_line_) {
      s.exited_green_zone = true;
    } else if (s.exited_green_zone && norm(s.goal - x) < s.init_distance) {
      avoided = true;
    }
    auto cap = [](int i) { return ((i % 4) + 4) % 4; };
    if (s.search_clockwise) {
      for (int i = s.desired_laser; i > s.desired_laser - 4; --i) {
        if (i < s.max_reached_laser) s.max_reached_laser = i;
        if (i <= s.max_reached_laser + 1) {
          s.local_laser = cap(i);
          if (ob.laser[s.local_laser] > d_laser_) break;
        }
      }
      if (ob.laser[s.local_laser] < d_laser_) {
        s.search_clockwise = false;
        s.max_reached_laser = s.desired_laser;
      }
    } else {
      for (int i = s.desired_laser; i < s.desired_laser + 4; ++i) {
        if (i > s.max_reached_laser) s.max_reached_laser = i;
        if (i >= s.max_reached_laser - 1) {
          s.local_laser = cap(i);
          if (ob.laser[s.local_laser] > d_laser_) break;
        }
      }
      if (ob.laser[s.local_laser] < d_laser_) {
        s.search_clockwise = true;
        s.max_reached_laser = s.desired_laser;
      }
    }
    if (avoided) {
      enter_line(s, ob);
      return line_following(s, ob);
    }
    return laser_direction(s.local_laser) * speed();
  }

  double w_, phi_p_, phi_g_, w_explore_, r_r_, t_wp_, d_wp_, d_laser_, d_swarm_, d_line_, k_laser_,
      k_swarm_, d_laser_repulse_, r_range_, threshold_;
};

}  // namespace

BuiltinController sniffy_bug_prose_controller() {
  BuiltinController c;
  c.name = "sniffy-bug-prose";
  c.summary =
      "Sniffy Bug as the paper's prose describes it (random points around the agent, a 1 ppm "
      "detection threshold); sniffy-bug is the paper's code";
  c.source =
      "Duisterhof et al., Sniffy Bug: a fully autonomous swarm of gas-seeking nano quadcopters "
      "in cluttered environments, IROS 2021 (section III-B, Algorithm 1, Table I)";
  c.tuned_on =
      "the paper's Table I values (evolved on AutoGDM's environments); none of autogdm's suites";
  add_sniffy_bug_table1(c);
  c.params.push_back(
      {"r_range", 10.0, 0, 20, "size of the square random points come from, m (r_range)", false});
  c.params.push_back({"threshold", 1.0, 0, 100, "detection threshold, ppm", false});
  c.make = [](const Params& p) { return std::make_unique<SniffyBug>(p); };
  return c;
}

}  // namespace autogdm
