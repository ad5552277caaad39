// Sniffy Bug as the paper's code runs it: Duisterhof/sniffybug-swarmulator at commit b3fec82
// (the version holding the paper's final evaluation scripts), controller
// sw/simulation/controllers/bug_repulsion/bug_repulsion.{h,cpp}, helpers from sw/math/auxiliary.h.
// Re-implemented here step by step (no code copied); docs/benchmark.md maps every function.
//
// The code works in Swarmulator's frame: positions (X east, Y north) in the arena's frame (walls
// centred on the origin), headings clockwise from north (get_heading_to_point = atan2(dx, dy)),
// lasers 0..3 at body headings 0, pi/2, pi, 3pi/2 clockwise (forward, right, back, left) and
// body-frame commands (forward, right). This file converts autogdm's observation (odometry
// counter-clockwise, lasers forward, left, back, right) into that frame and the command back, so
// every comparison the code makes, including its slips, is made on the same numbers.
//
// Slips of the code kept by default (fix_slips = 0) and fixed with fix_slips = 1:
//  1. update_direction compares line_heading (in [pi, 3pi) after get_heading_to_point's "psi < pi:
//     add 2 pi") with lower_idx * pi/2 + orientation, unwrapped, so the laser picked to follow
//     the line often is not the one nearer the goal direction.
//  2. wall_follow_init compares a body-frame heading with world-frame laser headings.
//  3. update_follow_laser compares two headings without wrapping them.
// Reads of laser_ranges past index 3 (follow_wall can reach index 4 or -1 when max_reached_laser
// is left over from an earlier wall) read the laser in the same direction (index mod 4).
#include <algorithm>
#include <cmath>

#include "builtin.hpp"
#include "sniffy_bug_table.hpp"
#include "steering.hpp"

namespace autogdm {
namespace {

constexpr double kHalfPi = M_PI / 2;

struct Line {
  Vec2 p0, p1;
  double a = 0, b = 0, c = 0;
};

// sw/math/auxiliary.h get_heading_to_point: clockwise from +Y, "placed" by adding 2 pi whenever
// below pi (so in [pi, 3 pi)).
double heading_to(Vec2 from, Vec2 to) {
  double psi = std::atan2(to.x - from.x, to.y - from.y);
  if (psi < M_PI)
    psi += 2 * M_PI;
  else if (psi > M_PI)
    psi -= 2 * M_PI;
  return psi;
}

double positive_angle(double a) {
  while (a < 0) a += 2 * M_PI;
  while (a > 2 * M_PI) a -= 2 * M_PI;
  return a;
}

int cap_laser(int i) {
  while (i < 0) i += 4;
  while (i > 3) i -= 4;
  return i;
}

// update_line: a x + b y + c = 0 through p0 and p1 (all zero when they coincide).
Line make_line(Vec2 p0, Vec2 p1) {
  Line l{p0, p1};
  double dx = p1.x - p0.x, dy = p1.y - p0.y;
  if (dx == 0 && dy == 0) return l;
  if (dx == 0) {
    l.a = 1, l.b = 0, l.c = -p0.x;
  } else if (dy == 0) {
    l.a = 0, l.b = 1, l.c = -p0.y;
  } else {
    l.a = 1, l.b = -dx / dy, l.c = -l.a * p0.x - l.b * p0.y;
  }
  return l;
}

// get_distance_to_line (NaN for the all-zero line, which every comparison then rejects).
double distance_to_line(const Line& l, Vec2 p) {
  return std::abs(l.a * p.x + l.b * p.y + l.c) / std::sqrt(l.a * l.a + l.b * l.b);
}

// The smallest angle between two headings.
double angle_between(double a, double b) {
  double d = positive_angle(a - b);
  return std::min(d, 2 * M_PI - d);
}

}  // namespace

// One agent's controller state: the members of bug_repulsion that the code changes.
struct SniffyBugCodeState {
  Rng rng;
  Vec2 goal{};  // uninitialised in the code (zero on a fresh heap): the arena's centre
  Vec2 own_best_position{};
  double own_best = -1;    // Agent::best_agent_gas
  double swarm_best = -1;  // environment.best_gas, rebuilt from the broadcasts
  Vec2 swarm_best_position{};
  double best_known = 0;  // best_known_conc
  double iteration_start = 0;
  Line line{};
  double line_heading = 0;
  int lower = 0, upper = 0, following = 0;
  int status = 0, previous_status = 0;  // 0 line, 1 wall, 2 swarm
  bool search_left = false, left_line_zone = false;
  int start_laser = 0, start_corrected = 0, max_reached = 0;
  double init_dist_to_goal = 0;
};

class SniffyBugCode : public PerAgentController<SniffyBugCodeState> {
 public:
  explicit SniffyBugCode(const Params& p)
      : omega_(p["w"]),
        phi_p_(p["phi_p"]),
        phi_g_(p["phi_g"]),
        omega_pre_(p["w_explore"]),
        rand_p_pre_(p["r_r"]),
        update_time_(p["t_wp"]),
        dist_reached_goal_(p["d_wp"]),
        laser_warning_(p["d_laser"]),
        swarm_warning_(p["d_swarm"]),
        line_max_dist_(p["d_line"]),
        k_laser_(p["k_laser"]),
        k_swarm_(p["k_swarm"]),
        swarm_laser_warning_(p["d_laser_repulse"]),
        threshold_(p["threshold"]),
        fix_slips_(p["fix_slips"] != 0),
        random_around_agent_(p["random_around_agent"] != 0),
        r_range_(p["r_range"]) {}

 protected:
  Vec2 command(SniffyBugCodeState& s, const Observation& ob) override {
    load(ob);
    // update_best_wps, with environment.best_gas shared through the broadcasts.
    if (ob.gas > s.own_best) {
      s.own_best = ob.gas;
      s.own_best_position = pos_;
    }
    consider(s, ob.gas, pos_);
    for (const Neighbour& n : ob.neighbours) consider(s, n.gas, to_arena(n.position));

    if (s.swarm_best > s.best_known) {  // a new waypoint for everyone when the swarm improves
      s.best_known = s.swarm_best;
      generate_new_wp(s, ob.t);
      s.status = s.previous_status = 0;
    }
    if (ob.t - s.iteration_start >= update_time_ || norm(s.goal - pos_) < dist_reached_goal_) {
      generate_new_wp(s, ob.t);
      s.status = s.previous_status = 0;
    } else if (ob.t == 0.0) {
      s.goal = random_point(s);
      s.line = make_line(pos_, s.goal);
      update_direction(s);
    }
    update_status(s);
    Vec2 v;
    switch (s.status) {
      case 0:
        v = follow_line(s);
        break;
      case 1:
        v = follow_wall(s);
        break;
      default:
        v = repulse_swarm(s);
        break;
    }
    // Body (forward, right) -> autogdm's body (forward, left).
    return {v.x, -v.y};
  }

 private:
  // The observation in the code's frame.
  void load(const Observation& ob) {
    const ArenaPose& start = info().starts.at(size_t(ob.agent));
    yaw_ = start.yaw;
    origin_ = start.position;
    pos_ = to_arena(ob.position);
    // get_orientation(): the yaw as a compass heading, wrapped to [-pi, pi].
    orientation_ = std::remainder(kHalfPi - yaw_, 2 * M_PI);
    for (int k = 0; k < 4; ++k) laser_[k] = ob.laser[size_t((4 - k) % 4)];
    others_.clear();
    for (const Neighbour& n : ob.neighbours) others_.push_back(to_arena(n.position));
    std::sort(others_.begin(), others_.end(),
              [&](Vec2 a, Vec2 b) { return norm(a - pos_) < norm(b - pos_); });
  }
  Vec2 to_arena(Vec2 odometry) const { return origin_ + rotate(odometry, yaw_); }
  double laser(int k) const { return laser_[cap_laser(k)]; }

  void consider(SniffyBugCodeState& s, double gas, Vec2 where) const {
    if (gas > s.swarm_best) {
      s.swarm_best = gas;
      s.swarm_best_position = where;
    }
  }

  Vec2 random_point(SniffyBugCodeState& s) const {
    if (random_around_agent_)
      return pos_ + Vec2{s.rng.uniform(-0.5, 0.5) * r_range_, s.rng.uniform(-0.5, 0.5) * r_range_};
    Vec2 h = info().arena_half_size;
    return {s.rng.uniform(-h.x, h.x), s.rng.uniform(-h.y, h.y)};
  }

  // generate_new_wp: PSO when anyone has smelled gas, else a pull towards a random point.
  void generate_new_wp(SniffyBugCodeState& s, double t) {
    s.iteration_start = t;
    double r_p = s.rng.uniform(), r_g = s.rng.uniform();
    Vec2 v;
    if (s.swarm_best > threshold_) {
      v = omega_ * (s.goal - pos_) + phi_p_ * r_p * (s.own_best_position - pos_) +
          phi_g_ * r_g * (s.swarm_best_position - pos_);
    } else {
      Vec2 r = random_point(s);
      v = rand_p_pre_ * (r - pos_) + omega_pre_ * (s.goal - pos_);
    }
    s.goal = pos_ + v;
    s.line = make_line(pos_, s.goal);
    update_direction(s);
    s.status = 0;
  }

  // update_direction: the two lasers around the goal's direction and the one to follow.
  void update_direction(SniffyBugCodeState& s) const {
    s.line_heading = heading_to(pos_, s.goal);
    double corrected = positive_angle(s.line_heading - orientation_);
    s.lower = cap_laser(int(corrected / kHalfPi));
    s.upper = cap_laser(s.lower + 1);
    double lower_heading = s.lower * kHalfPi + orientation_;
    double off = fix_slips_ ? angle_between(s.line_heading, lower_heading)
                            : std::abs(s.line_heading - lower_heading);
    s.following = off > M_PI / 4 ? s.upper : s.lower;
  }

  // update_follow_laser: back towards the line from whichever side the agent drifted to.
  void update_follow_laser(SniffyBugCodeState& s) const {
    double now = heading_to(pos_, s.goal);
    bool clockwise =
        fix_slips_ ? std::remainder(now - s.line_heading, 2 * M_PI) > 0 : now > s.line_heading;
    s.following = clockwise ? s.upper : s.lower;
  }

  Vec2 follow_line(SniffyBugCodeState& s) const {
    if (distance_to_line(s.line, pos_) > line_max_dist_) update_follow_laser(s);
    double h = s.following * kHalfPi;
    return Vec2{std::cos(h), std::sin(h)} * speed();
  }

  bool free_to_goal(const SniffyBugCodeState& s) const {
    return laser(s.lower) > laser_warning_ && laser(s.upper) > laser_warning_;
  }

  // check_back_in_line: true once the agent left the line's zone and came back closer to the goal.
  bool check_back_in_line(SniffyBugCodeState& s) const {
    double dist = distance_to_line(s.line, pos_), dist_goal = norm(pos_ - s.goal);
    if (dist > line_max_dist_ && !s.left_line_zone) s.left_line_zone = true;
    if (s.left_line_zone && dist < line_max_dist_ && s.init_dist_to_goal - dist_goal > 0) {
      s.left_line_zone = false;
      return true;
    }
    return false;
  }

  void wall_follow_init(SniffyBugCodeState& s) const {
    s.init_dist_to_goal = norm(pos_ - s.goal);
    s.left_line_zone = false;
    double corrected = positive_angle(heading_to(pos_, s.goal) - orientation_);
    int lo = cap_laser(int(corrected / kHalfPi)), up = cap_laser(lo + 1);
    double to_lower, to_upper;
    if (fix_slips_) {
      to_lower = angle_between(corrected, lo * kHalfPi);
      to_upper = angle_between(corrected, up * kHalfPi);
    } else {  // a body-frame heading against world-frame laser headings, as the code does
      to_lower = std::abs(corrected - positive_angle(lo * kHalfPi + orientation_));
      to_upper = std::abs(corrected - positive_angle(up * kHalfPi + orientation_));
    }
    if (to_lower > to_upper) {
      s.start_laser = up;
      s.search_left = true;
    } else {
      s.start_laser = lo;
      s.search_left = false;
    }
  }

  // update_status: swarming beats everything; leaving it or getting back on the line restarts
  // line following; a blocked line starts wall following. The order of the tests (and the side
  // effects of check_back_in_line) is the code's.
  void update_status(SniffyBugCodeState& s) const {
    if (!others_.empty() && norm(others_.front() - pos_) < swarm_warning_) {
      s.status = 2;
    } else if (s.previous_status == 2) {
      s.status = 0;
      s.line = make_line(pos_, s.goal);
      update_direction(s);
    } else if (check_back_in_line(s) && s.previous_status == 1) {
      s.status = 0;
      s.line = make_line(pos_, s.goal);
      update_direction(s);
    } else if (!free_to_goal(s) && s.previous_status == 0) {
      s.status = 1;
      wall_follow_init(s);
    }
    s.previous_status = s.status;
  }

  // follow_wall with update_start_laser and reset_wall_follower.
  Vec2 follow_wall(SniffyBugCodeState& s) const {
    if (s.search_left)
      s.start_corrected = s.max_reached < s.start_laser ? s.max_reached + 1 : s.start_laser;
    else
      s.start_corrected = s.max_reached > s.start_laser ? s.max_reached - 1 : s.start_laser;
    int local = s.start_corrected;
    if (!s.search_left) {
      for (int i = s.start_corrected; i < s.start_laser + 4; ++i) {
        local = cap_laser(i);
        if (laser(local) > laser_warning_) {
          if (i > s.max_reached) s.max_reached = i;
          break;
        }
      }
    } else {
      for (int i = s.start_corrected; i > s.start_laser - 4; --i) {
        local = cap_laser(i);
        if (laser(local) > laser_warning_) {
          if (i < s.max_reached) s.max_reached = i;
          break;
        }
      }
    }
    if (laser(local) < laser_warning_) {
      s.search_left = !s.search_left;
      s.max_reached = s.start_laser;
    }
    s.following = local;
    double h = local * kHalfPi;
    return Vec2{std::cos(h), std::sin(h)} * speed();
  }

  // repulse_swarm: towards the goal at full speed, pushed from close walls and agents, normalised.
  Vec2 repulse_swarm(const SniffyBugCodeState& s) const {
    double psi = positive_angle(heading_to(pos_, s.goal) - orientation_);
    Vec2 v = Vec2{std::cos(psi), std::sin(psi)} * speed();
    for (int k = 0; k < 4; ++k) {
      if (laser(k) < swarm_laser_warning_) {
        double away = k * kHalfPi - M_PI;
        v += Vec2{std::cos(away), std::sin(away)} * (k_laser_ * (swarm_laser_warning_ - laser(k)));
      }
    }
    for (Vec2 other : others_) {
      double d = norm(other - pos_);
      if (d < swarm_warning_) {
        double away = heading_to(pos_, other) - orientation_ - M_PI;
        v += Vec2{std::cos(away), std::sin(away)} * (k_swarm_ * (swarm_warning_ - d));
      }
    }
    return with_length(v, speed());
  }

  double omega_, phi_p_, phi_g_, omega_pre_, rand_p_pre_, update_time_, dist_reached_goal_,
      laser_warning_, swarm_warning_, line_max_dist_, k_laser_, k_swarm_, swarm_laser_warning_,
      threshold_;
  bool fix_slips_, random_around_agent_;
  double r_range_;
  // This step's observation in the code's frame (set by load()).
  double yaw_ = 0, orientation_ = 0;
  Vec2 origin_, pos_;
  double laser_[4] = {};
  std::vector<Vec2> others_;
};

BuiltinController sniffy_bug_controller() {
  BuiltinController c;
  c.name = "sniffy-bug";
  c.summary =
      "PSO waypoints tracked by a bug algorithm (line following, wall following, swarming), as "
      "the paper's code bug_repulsion.cpp runs it";
  c.source =
      "Duisterhof et al., Sniffy Bug, IROS 2021 (Table I); code: Duisterhof/sniffybug-swarmulator "
      "b3fec82, sw/simulation/controllers/bug_repulsion/bug_repulsion.{h,cpp}";
  c.tuned_on =
      "preset evolved: the paper's evolution, on AutoGDM's own environments (Table I); preset "
      "manual: the paper's hand-tuned values; none of autogdm's suites";
  add_sniffy_bug_table1(c);
  c.params.push_back({"threshold", 0.0, 0, 100,
                      "PSO seeking starts once the swarm's best reading exceeds this, ppm (the "
                      "code: best_gas > 0)",
                      false});
  c.params.push_back({"fix_slips", 0.0, 0, 1,
                      "1: fix the code's three heading-comparison slips (sniffy_bug.cpp's header)",
                      false});
  c.params.push_back({"random_around_agent", 0.0, 0, 1,
                      "1: random points in a square of r_range around the agent (the paper's "
                      "prose) instead of the arena's bounds (the code)",
                      false});
  c.params.push_back(
      {"r_range", 10.0, 0, 20, "side of that square, m (with random_around_agent = 1)", false});
  c.make = [](const Params& p) { return std::make_unique<SniffyBugCode>(p); };
  return c;
}

}  // namespace autogdm
