// Sniffy Bug's decisions step by step against bug_repulsion.cpp (Duisterhof/sniffybug-swarmulator
// b3fec82, sw/simulation/controllers/bug_repulsion/), with no data from outside the repository:
// one agent that smells gas where it stands, so that every waypoint the code draws is determined
// (its PSO terms towards its own and the swarm's best point vanish there, and the random weights
// with them), then a wall, then a neighbour. The expected commands are worked out here from the
// code's formulas (comments give them by hand); another controller cannot produce them.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "controllers/builtin.hpp"
#include "controllers/params.hpp"

namespace autogdm {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Agent {
  std::unique_ptr<Controller> controller;
  Params params;
};

Agent evolved_sniffy_bug(const RunInfo& info) {
  const BuiltinController* b = find_builtin("sniffy-bug");
  Params p(b->params);
  for (const auto& [name, value] : b->presets.at("evolved")) p.set(name, value);
  Agent a{b->make(p), p};
  a.controller->begin(info);
  return a;
}

Vec2 command(Agent& a, const Observation& ob) {
  std::vector<Observation> obs{ob};
  std::vector<Command> out(1);
  a.controller->step(obs, out);
  return out[0].velocity;
}

TEST(SniffyBugFidelity, DecisionsFollowBugRepulsionStepByStep) {
  // One agent at (4, -3) in the arena's frame, facing north (yaw pi/2: the code's compass
  // orientation 0), so its body frame (forward, left) is (north, west).
  RunInfo info;
  info.agents = 1;
  info.speed = 0.5;
  info.seed = 5;
  info.arena_half_size = {5, 5};
  info.starts = {{{4, -3}, kPi / 2}};
  Agent a = evolved_sniffy_bug(info);
  const double w = a.params["w"], d_wp = a.params["d_wp"], d_laser = a.params["d_laser"];
  const double d_swarm = a.params["d_swarm"], d_rep = a.params["d_laser_repulse"];
  const double k_laser = a.params["k_laser"], k_swarm = a.params["k_swarm"];
  ASSERT_LT(w * 5, d_wp);  // every new waypoint lies within d_wp: one is drawn every step

  Observation ob;
  ob.agent = 0;
  ob.position = {0, 0};  // odometry: where it started
  ob.laser = {9, 9, 9, 9};
  ob.gas = 5;

  // t = 0. update_best_wps: 5 > best_agent_gas and best_gas, so both best points are here; the
  // swarm improved (5 > best_known_conc 0): generate_new_wp with best_gas > 0 gives goal =
  // pos + omega (goal - pos) + phi_p r_p (pos - pos) + phi_g r_g (pos - pos) = pos + omega (0 -
  // pos), the goal starting at the arena's centre; that goal is within dist_reached_goal, so a
  // second waypoint, pos - omega^2 pos. Both lie towards the centre: line_heading =
  // get_heading_to_point = atan2(-4, 3) + 2 pi = 5.356 (53 degrees west of north);
  // update_direction: lower laser (int)(5.356 / (pi/2)) = 3 (west), upper 0 (north); |5.356 -
  // 3 pi/2| = 0.644 <= pi/4, so it follows laser 3. follow_line: (cos 3pi/2, sin 3pi/2) v in the
  // code's (forward, right) = (0, -0.5): west, i.e. (0, 0.5) in autogdm's (forward, left).
  Vec2 v = command(a, ob);
  EXPECT_NEAR(v.x, 0, 1e-12);
  EXPECT_NEAR(v.y, 0.5, 1e-12);

  // t = 0.1, still there, a wall 0.3 m to the west (autogdm's left laser). A new waypoint (within
  // d_wp), towards the centre as before. update_status: from line following (previous status 0)
  // the lower laser (3) reads under laser_warning, so wall following: wall_follow_init compares
  // the goal's body heading 5.356 with the lasers' headings 3pi/2 (0.644 away) and 0 (5.356 away,
  // unwrapped as the code does): start_laser 3, search_left false. follow_wall scans 3 (blocked),
  // then 4 -> 0 (north, 9 m free): laser 0, (cos 0, sin 0) v = forward at 0.5.
  ob.t = 0.1;
  ob.laser = {9, 0.3, 9, 9};
  ASSERT_LT(0.3, d_laser);
  v = command(a, ob);
  EXPECT_NEAR(v.x, 0.5, 1e-12);
  EXPECT_NEAR(v.y, 0, 1e-12);

  // t = 0.2, a neighbour 0.5 m to the east (autogdm's body frame: 0.5 m to the right, -y), within
  // swarm_warning: repulse_swarm. Attraction: the goal's body heading psi = 5.356, (cos psi, sin
  // psi) v = (0.3, -0.4) in (forward, right). The west laser (0.3 m, under the repulsion distance)
  // pushes along its heading minus pi, 3pi/2 - pi = pi/2 (east): (0, 1) k_laser (d_rep - 0.3). The
  // neighbour (heading pi/2 + 2pi) pushes along 5pi/2 - pi (west): (0, -1) k_swarm (d_swarm -
  // 0.5). The sum normalised to v; autogdm's (forward, left) flips the second component.
  ob.t = 0.2;
  ob.neighbours = {{1, {0, -0.5}, 5}};
  ASSERT_LT(0.5, d_swarm);
  ASSERT_LT(0.3, d_rep);
  const double psi = std::atan2(-4.0, 3.0) + 2 * kPi;
  double fx = std::cos(psi) * 0.5, fr = std::sin(psi) * 0.5;
  EXPECT_NEAR(fx, 0.3, 1e-12);
  EXPECT_NEAR(fr, -0.4, 1e-12);
  fr += k_laser * (d_rep - 0.3) - k_swarm * (d_swarm - 0.5);
  const double n = std::hypot(fx, fr);
  v = command(a, ob);
  EXPECT_NEAR(v.x, fx / n * 0.5, 1e-9);
  EXPECT_NEAR(v.y, -fr / n * 0.5, 1e-9);
  EXPECT_NEAR(std::hypot(v.x, v.y), 0.5, 1e-12);

  // t = 0.3, the neighbour gone. The waypoint drawn this step (within d_wp, as every step)
  // resets status and previous_status to 0 (generate_new_wp), so update_status does not pass
  // through "previous status 2": from line following, the blocked west laser starts wall
  // following again, and follow_wall finds north free: forward at 0.5.
  ob.t = 0.3;
  ob.neighbours.clear();
  v = command(a, ob);
  EXPECT_NEAR(v.x, 0.5, 1e-12);
  EXPECT_NEAR(v.y, 0, 1e-12);

  // t = 0.4, the wall gone too: line following along laser 3 (west), as at t = 0.
  ob.t = 0.4;
  ob.laser = {9, 9, 9, 9};
  v = command(a, ob);
  EXPECT_NEAR(v.x, 0, 1e-12);
  EXPECT_NEAR(v.y, 0.5, 1e-12);
}

// Without gas the first goal is the code's random point in the arena's bounds (rg.uniform_float
// over x and y) when the agent starts farther than dist_reached_goal from the centre, and the
// command is always along one of the four lasers at the desired speed while it follows a line.
TEST(SniffyBugFidelity, LineFollowingCommandsAreAlongALaserAtFullSpeed) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    RunInfo info;
    info.agents = 1;
    info.speed = 0.5;
    info.seed = seed;
    info.starts = {{{4.9, -4.9}, 0.1 * double(seed)}};
    Agent a = evolved_sniffy_bug(info);
    Observation ob;
    ob.laser = {9, 9, 9, 9};
    Vec2 v = command(a, ob);
    const double forward = std::abs(v.x), side = std::abs(v.y);
    EXPECT_TRUE((forward < 1e-12 && std::abs(side - 0.5) < 1e-12) ||
                (side < 1e-12 && std::abs(forward - 0.5) < 1e-12))
        << "seed " << seed << ": " << v.x << ", " << v.y;
  }
}

}  // namespace
}  // namespace autogdm
