#include "sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/random.hpp"

namespace autogdm {
namespace {

// Distance from p to the nearest solid cell (outside the raster counts as solid), looked for up
// to `radius`; returns radius when none is nearer.
double wall_clearance(const World& w, Vec2 p, double radius) {
  double best = radius;
  int ci = int(std::floor((p.x - w.origin.x) / w.cell)),
      cj = int(std::floor((p.y - w.origin.y) / w.cell));
  int reach = int(std::ceil(radius / w.cell)) + 1;
  for (int j = cj - reach; j <= cj + reach; ++j) {
    for (int i = ci - reach; i <= ci + reach; ++i) {
      bool solid = i < 0 || j < 0 || i >= w.nx || j >= w.ny || w.solid[size_t(j) * w.nx + i];
      if (!solid) continue;
      double x0 = w.origin.x + i * w.cell, y0 = w.origin.y + j * w.cell;
      double dx = std::max({x0 - p.x, 0.0, p.x - (x0 + w.cell)});
      double dy = std::max({y0 - p.y, 0.0, p.y - (y0 + w.cell)});
      best = std::min(best, std::hypot(dx, dy));
    }
  }
  return best;
}

}  // namespace

std::vector<Spawn> draw_spawns(const World& w, const SimOptions& o, uint64_t seed) {
  Rng rng(seed);
  std::vector<size_t> cells;
  for (size_t c = 0; c < w.region.size(); ++c) {
    if (!w.region[c]) continue;
    Vec2 centre = w.cell_centre(int(c % w.nx), int(c / w.nx));
    if (norm(centre - w.source) + w.cell < o.spawn_min_source) continue;
    if (wall_clearance(w, centre, o.spawn_clearance + w.cell) + w.cell < o.spawn_clearance)
      continue;
    cells.push_back(c);
  }
  auto valid = [&](Vec2 p) {
    return w.in_region(p) && norm(p - w.source) >= o.spawn_min_source &&
           wall_clearance(w, p, o.spawn_clearance) >= o.spawn_clearance;
  };
  auto random_point = [&](size_t c) {
    int i = int(c % w.nx), j = int(c / w.nx);
    return w.origin + Vec2{(i + rng.uniform()) * w.cell, (j + rng.uniform()) * w.cell};
  };
  for (int attempt = 0; attempt < 500 && !cells.empty(); ++attempt) {
    std::vector<Spawn> spawns;
    Vec2 first = random_point(cells[size_t(rng.uniform_int(0, (long long)cells.size() - 1))]);
    if (!valid(first)) continue;
    spawns.push_back({first, 0});
    for (int a = 1; a < o.agents; ++a) {
      bool placed = false;
      for (int tries = 0; tries < 200 && !placed; ++tries) {
        const Spawn& next_to = spawns[size_t(rng.uniform_int(0, (long long)spawns.size() - 1))];
        double angle = rng.uniform(0, 2 * M_PI), r = rng.uniform(o.spawn_min_gap, o.spawn_max_gap);
        Vec2 p = next_to.position + Vec2{r * std::cos(angle), r * std::sin(angle)};
        if (!valid(p)) continue;
        bool apart = true;
        for (const Spawn& s : spawns) apart = apart && norm(s.position - p) >= o.spawn_min_gap;
        if (!apart || w.walls.first_hit(next_to.position, p) >= 0) continue;
        spawns.push_back({p, 0});
        placed = true;
      }
      if (!placed) break;
    }
    if (int(spawns.size()) != o.agents) continue;
    for (Spawn& s : spawns) s.heading = rng.uniform(0, 2 * M_PI);
    return spawns;
  }
  throw Error(w.gas_path.string() + ": no room to spawn " + std::to_string(o.agents) +
              " agents in the source's free region at least " + format_number(o.spawn_min_source) +
              " m from the source, " + format_number(o.spawn_clearance) + " m from walls and " +
              format_number(o.spawn_min_gap) + " .. " + format_number(o.spawn_max_gap) +
              " m apart");
}

const std::vector<std::pair<std::string, std::string>>& rule_preset(const std::string& rules) {
  // swarmulator: Duisterhof/sniffybug-swarmulator at b3fec82 (docs/benchmark.md cites each line).
  static const std::vector<std::pair<std::string, std::string>> swarmulator = {
      {"dynamics", "particle-oriented-xy"},
      {"velocity_gain", "1"},
      {"crash_check", "before-move"},
      {"crash_laser", "0.1"},
      {"crash_agents", "0.5"},
      {"gas_update", "0"},
      {"gas_time", "hold"},
      {"gas_sampling", "cell"},
      {"gas_quantum", "0.001"},
      {"laser_range", "0"},
      {"laser_offset", "-1"},
      {"crashed_agents", "visible"},
      {"spawn_min_gap", "0.8"},
      {"spawns", "auto"},
      {"clock", "after-agent-0"},
      {"never_time", "100"},
      {"collision_penalty", "0"}};
  // autogdm-1: the rules autogdm's bench had before (turn 1), kept for comparison.
  static const std::vector<std::pair<std::string, std::string>> autogdm1 = {
      {"dynamics", "point-mass"}, {"velocity_gain", "5"},       {"crash_check", "after-move"},
      {"crash_laser", "0.1"},     {"crash_agents", "0.5"},      {"gas_update", "1"},
      {"gas_time", "hold"},       {"gas_sampling", "bilinear"}, {"gas_quantum", "0"},
      {"laser_range", "4"},       {"laser_offset", "0"},        {"crashed_agents", "removed"},
      {"spawn_min_gap", "0.6"},   {"spawns", "random"},         {"clock", "shared"},
      {"never_time", "0"},        {"collision_penalty", "1"}};
  if (rules == "swarmulator") return swarmulator;
  if (rules == "autogdm-1") return autogdm1;
  throw Error("--rules must be swarmulator or autogdm-1, not '" + rules + "'");
}

std::vector<Spawn> spawns_for(const World& w, const SimOptions& o, uint64_t seed) {
  std::string where = (w.gas_path.parent_path() / "spawns.json").string();
  bool fixed = o.spawns == "env";
  bool candidates = o.spawns == "auto" && !w.spawn_candidates.empty();
  if (fixed) {
    if (int(w.env_spawns.size()) < o.agents)
      throw Error(where + ": holds " + std::to_string(w.env_spawns.size()) +
                  " fixed spawns, fewer than the " + std::to_string(o.agents) + " agents");
    // As Swarmulator with spawn_pnts.txt: agent k starts at point k with heading k, every run.
    return {w.env_spawns.begin(), w.env_spawns.begin() + o.agents};
  }
  if (!candidates) return draw_spawns(w, o, seed);
  // As Swarmulator's "in_area" start: rows of the free points drawn at random, at least
  // spawn_min_gap apart, headings uniform; none so near a wall (its segments with their margin)
  // that it would start crashed.
  Rng rng(seed);
  const auto& c = w.spawn_candidates;
  auto clear = [&](Vec2 p) {
    for (const WallSegment& s : w.walls.segments()) {
      Vec2 q{std::clamp(p.x, s.a.x, s.b.x), std::clamp(p.y, s.a.y, s.b.y)};
      if (norm(p - q) <= o.crash_laser + kSwarmulatorMargin) return false;
    }
    return true;
  };
  for (int attempt = 0; attempt < 1000; ++attempt) {
    std::vector<Spawn> out;
    for (int tries = 0; tries < 200 && int(out.size()) < o.agents; ++tries) {
      Vec2 p = c[size_t(rng.uniform_int(0, (long long)c.size() - 1))];
      bool apart = true;
      for (const Spawn& s : out) apart = apart && norm(s.position - p) >= o.spawn_min_gap;
      if (apart && w.in_region(p) && clear(p)) out.push_back({p, 0});
    }
    if (int(out.size()) != o.agents) continue;
    for (Spawn& s : out) s.heading = rng.uniform(-M_PI, M_PI);
    return out;
  }
  throw Error(where + ": no " + std::to_string(o.agents) + " of its " + std::to_string(c.size()) +
              " free points lie in the source's region " + format_number(o.spawn_min_gap) +
              " m apart");
}

// The state of one episode. Members keep the names the loop had when it was one function.
struct Episode::State {
  const World& w;
  const SimOptions& o;
  std::vector<Spawn> spawns;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  int n = 0;
  RunResult result;
  RunInfo info;
  double laser_range = 0, laser_offset = 0;
  std::vector<Vec2> pos, vel;
  std::vector<double> cos_h, sin_h, gas;
  std::vector<std::array<double, 4>> lasers;
  std::vector<bool> crashed;
  std::vector<Observation> obs;
  Rng noise;  // the same draws for every controller
  // Sensors: each agent's own noise stream, the same for every controller of this run.
  std::vector<GasSensor> sensors;
  std::vector<double> air;  // the concentration at each agent
  Rng wind_noise;
  long steps = 0, track_stride = 0, step = 0;
  double gas_time = -1;
  bool reached_any = false, finished = false, closed = false;

  State(const World& world, const SimOptions& options, const std::vector<Spawn>& s, uint64_t seed)
      : w(world),
        o(options),
        spawns(s),
        n(int(s.size())),
        noise(mix_seed(seed, 0x7e1a71e)),
        wind_noise(mix_seed(seed, 0xa4e403e7ULL)) {
    const size_t count = size_t(n);
    result.environment = w.name;
    result.agents.resize(count);
    info.agents = n;
    info.dt = o.dt;
    info.speed = o.speed;
    info.run_length = o.run_length;
    info.seed = seed;
    info.has_wind = !w.wind.empty();
    Vec2 arena_centre = (w.arena_min + w.arena_max) * 0.5;
    info.arena_half_size = (w.arena_max - w.arena_min) * 0.5;
    for (const Spawn& sp : spawns) info.starts.push_back({sp.position - arena_centre, sp.heading});
    // Swarmulator's lasers reach past the whole arena (environment.env_diagonal).
    laser_range = o.laser_range > 0 ? o.laser_range : norm(w.arena_max - w.arena_min);
    info.laser_range = laser_range;
    laser_offset = o.laser_offset >= 0 ? o.laser_offset : (w.line_walls ? 0 : w.cell / 2);
    pos.resize(count);
    vel.resize(count);
    cos_h.resize(count);
    sin_h.resize(count);
    gas.resize(count);
    lasers.resize(count);
    crashed.assign(count, false);
    obs.resize(count);
    air.assign(count, 0.0);
    GasSensorSpec sensor_spec = o.gas_sensor;
    if (!w.gas_name.empty()) sensor_spec.gas = w.gas_name;
    for (int a = 0; a < n; ++a)
      sensors.emplace_back(sensor_spec, mix_seed(seed, 0x5e4503000ULL + uint64_t(a)));
    for (int a = 0; a < n; ++a) {
      pos[a] = spawns[a].position;
      cos_h[a] = std::cos(spawns[a].heading);
      sin_h[a] = std::sin(spawns[a].heading);
      AgentResult& r = result.agents[a];
      r.spawn = spawns[a];
      r.time_to_source = o.run_length;
      r.min_distance = norm(spawns[a].position - w.source);
      double shortest = w.shortest_path(spawns[a].position);
      r.shortest_path = std::max(0.0, shortest - o.success_radius);
    }
    for (int a = 0; a < n; ++a) read_lasers(a);
    steps = std::lround(o.run_length / o.dt);
    track_stride = o.track_every > 0 ? std::max(1L, std::lround(o.track_every / o.dt)) : 0;
    result.run_length = o.run_length;
    result.track_dt = double(track_stride) * o.dt;
    if (steps > 0)
      prepare_step();
    else
      finished = true;
  }

  Vec2 to_body(int a, Vec2 v) const {
    return Vec2{cos_h[a] * v.x + sin_h[a] * v.y, -sin_h[a] * v.x + cos_h[a] * v.y};
  }
  Vec2 to_world(int a, Vec2 v) const {
    return Vec2{cos_h[a] * v.x - sin_h[a] * v.y, sin_h[a] * v.x + cos_h[a] * v.y};
  }
  void read_lasers(int a) {
    for (int k = 0; k < 4; ++k) {
      double d = w.walls.ray(pos[a], to_world(a, laser_direction(k)), laser_range);
      lasers[a][k] = std::min(laser_range, d + laser_offset);
    }
  }
  double quantize(double v) const {
    return o.gas_quantum > 0 ? std::floor(v / o.gas_quantum + 1e-6) * o.gas_quantum : v;
  }
  double sample(const FieldSlice& f, double t, Vec2 p, int c) const {
    return o.gas_cell_lookup ? double(f.cell_at_time(t, p.x, p.y, c))
                             : double(f.at_time(t, o.gas_linear, p.x, p.y, c));
  }
  void crash(int a, double t, std::string reason) {
    if (crashed[a]) return;
    crashed[a] = true;
    vel[a] = {};
    result.agents[a].crashed = true;
    result.agents[a].crash_time = t;
    result.agents[a].crash_reason = std::move(reason);
  }

  // The start of a step: track point, crash checks before the move, the observations.
  void prepare_step() {
    double t = step * o.dt;
    if (track_stride && step % track_stride == 0)
      for (int a = 0; a < n; ++a) result.agents[a].track.push_back(pos[a]);
    // Gas (and wind) readings update every gas_update seconds of simulated time.
    double sample_t = o.gas_update > 0 ? std::floor(t / o.gas_update + 1e-9) * o.gas_update : t;
    const double t_next_tick = (step + 1) * o.dt;
    bool refresh = sample_t != gas_time;
    gas_time = sample_t;
    if (o.crash_before_move) {
      // Swarmulator's agent_thread.h: a move happens only while every laser reads above
      // crash_laser and the nearest other agent (crashed or not) is farther than crash_agents;
      // otherwise the agent stops there for good.
      for (int a = 0; a < n; ++a) {
        if (crashed[a]) continue;
        double nearest = 1e300;
        int nearest_id = -1;
        for (int b = 0; b < n; ++b) {
          if (b == a || (crashed[b] && !o.crashed_visible)) continue;
          double d = norm(pos[b] - pos[a]);
          if (d < nearest) nearest = d, nearest_id = b;
        }
        if (*std::min_element(lasers[a].begin(), lasers[a].end()) <= o.crash_laser)
          crash(a, t, "laser");
        else if (nearest <= o.crash_agents)
          crash(a, t, "agent " + std::to_string(nearest_id));
      }
    }
    for (int a = 0; a < n; ++a) {
      Observation& ob = obs[a];
      ob.agent = a;
      ob.crashed = crashed[a];
      // Swarmulator advances its clock after agent 0's update (agent_thread.h), so in a sequential
      // pass the others see the next tick's time.
      ob.t = a > 0 && o.clock_after_first ? t_next_tick : t;
      ob.position = to_body(a, pos[a] - spawns[a].position);
      ob.velocity = to_body(a, vel[a]);
      ob.laser = lasers[a];
      if (refresh) air[a] = quantize(sample(w.gas, o.gas_start + sample_t, pos[a], 0));
      gas[a] = o.gas_sensor.ideal() ? air[a] : sensors[a].step(air[a], t, o.dt);
      ob.gas = gas[a];
      ob.has_wind = info.has_wind;
      if (info.has_wind && refresh) {
        Vec2 wind{sample(w.wind, o.gas_start + sample_t, pos[a], 0),
                  sample(w.wind, o.gas_start + sample_t, pos[a], 1)};
        ob.wind = to_body(a, anemometer_reading(o.anemometer, wind, wind_noise));
      }
    }
    for (int a = 0; a < n; ++a) {
      // The other agents still flying, as UWB ranging and the radio give them.
      Observation& ob = obs[a];
      ob.neighbours.clear();
      if (crashed[a] && !o.crashed_visible) continue;
      for (int b = 0; b < n; ++b) {
        if (b == a || (crashed[b] && !o.crashed_visible)) continue;
        Vec2 rel = to_body(a, pos[b] - pos[a]);
        if (o.range_noise > 0)
          rel += Vec2{standard_normal(noise), standard_normal(noise)} * o.range_noise;
        ob.neighbours.push_back({b, ob.position + rel, gas[b]});
      }
    }
  }

  // The rest of a step: the moves, crash checks after them, the metrics.
  void advance(std::span<const Command> commands) {
    double t = step * o.dt;
    double t_next = t + o.dt;
    for (int a = 0; a < n; ++a) {
      if (crashed[a]) continue;
      Vec2 cmd = commands[a].velocity;
      if (!std::isfinite(cmd.x) || !std::isfinite(cmd.y)) {
        result.ok = false;
        result.failure = "the command for agent " + std::to_string(a) +
                         " at t = " + format_number(t) + " s is not a finite number";
        break;
      }
      Vec2 next;
      if (o.particle_dynamics) {
        // Swarmulator's particle_oriented_xy: each body-frame component saturated at the speed,
        // a = gain (v_cmd - v) in the world frame, v += a dt, x += v dt + a dt^2 / 2.
        cmd = {std::clamp(cmd.x, -o.speed, o.speed), std::clamp(cmd.y, -o.speed, o.speed)};
        Vec2 acc = (to_world(a, cmd) - vel[a]) * o.velocity_gain;
        vel[a] += acc * o.dt;
        next = pos[a] + vel[a] * o.dt + acc * (0.5 * o.dt * o.dt);
      } else {
        if (norm(cmd) > o.speed) cmd = with_length(cmd, o.speed);
        Vec2 target = to_world(a, cmd);
        double blend = std::min(1.0, o.velocity_gain * o.dt);
        vel[a] += (target - vel[a]) * blend;
        next = pos[a] + vel[a] * o.dt;
      }
      double hit = w.walls.first_hit(pos[a], next);
      AgentResult& r = result.agents[a];
      if (hit >= 0) {
        Vec2 stop = pos[a] + (next - pos[a]) * std::max(0.0, hit - 1e-6);
        r.path_length += norm(stop - pos[a]);
        pos[a] = stop;
        crash(a, t_next, "wall");
      } else {
        r.path_length += norm(next - pos[a]);
        pos[a] = next;
      }
    }
    if (!result.ok) {
      finished = true;
      return;
    }
    for (int a = 0; a < n; ++a) {
      if (crashed[a]) continue;
      read_lasers(a);
      if (o.crash_before_move) continue;
      for (double l : lasers[a]) {
        if (l < o.crash_laser) {
          crash(a, t_next, "laser");
          break;
        }
      }
    }
    for (int a = 0; a < n && !o.crash_before_move; ++a) {
      for (int b = a + 1; b < n; ++b) {
        if (crashed[a] || crashed[b]) continue;
        if (norm(pos[a] - pos[b]) < o.crash_agents) {
          crash(a, t_next, "agent " + std::to_string(b));
          crash(b, t_next, "agent " + std::to_string(a));
        }
      }
    }
    for (int a = 0; a < n; ++a) {
      AgentResult& r = result.agents[a];
      double d = norm(pos[a] - w.source);
      r.avg_distance += d;
      r.min_distance = std::min(r.min_distance, d);
      if (!r.reached && d <= o.success_radius) {
        r.reached = true;
        r.time_to_source = t_next;
        r.path_to_reach = r.path_length;
        r.path_efficiency =
            r.path_to_reach > 1e-9 ? std::min(1.0, r.shortest_path / r.path_to_reach) : 1.0;
        if (!reached_any || t_next < result.time_to_source) {
          reached_any = true;
          result.time_to_source = t_next;
          result.path_efficiency = r.path_efficiency;
        }
      }
    }
    if (++step < steps)
      prepare_step();
    else
      finished = true;
  }

  void close() {
    if (closed) return;
    closed = true;
    if (!reached_any) result.time_to_source = o.run_length;
    result.success = reached_any;
    double distance_sum = 0;
    for (AgentResult& r : result.agents) {
      // A failed run: each agent held where it was for the steps it did not fly.
      if (!result.ok && step < steps)
        r.avg_distance +=
            double(steps - step) * norm(pos[size_t(&r - result.agents.data())] - w.source);
      r.avg_distance /= double(std::max(1L, steps));
      distance_sum += r.avg_distance;
      result.collisions += r.crashed;
      if (track_stride) r.track.push_back(pos[size_t(&r - result.agents.data())]);
    }
    result.avg_distance = distance_sum / std::max(1, n);
    double never = o.never_time > 0 ? o.never_time : o.run_length;
    for (const AgentResult& r : result.agents)
      result.agents_time_to_source += (r.reached ? r.time_to_source : never) / std::max(1, n);
    result.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
};

Episode::Episode(const World& world, const SimOptions& options, const std::vector<Spawn>& spawns,
                 uint64_t controller_seed)
    : state_(std::make_unique<State>(world, options, spawns, controller_seed)) {}
Episode::~Episode() = default;
Episode::Episode(Episode&&) noexcept = default;
Episode& Episode::operator=(Episode&&) noexcept = default;

const RunInfo& Episode::info() const {
  return state_->info;
}
bool Episode::finished() const {
  return state_->finished;
}
long Episode::step_index() const {
  return state_->step;
}
long Episode::steps() const {
  return state_->steps;
}
std::span<const Observation> Episode::observations() const {
  return state_->obs;
}
void Episode::advance(std::span<const Command> commands) {
  if (state_->finished) throw Error("Episode::advance: the episode is over");
  if (commands.size() != state_->obs.size())
    throw Error("Episode::advance: " + std::to_string(commands.size()) + " commands for " +
                std::to_string(state_->obs.size()) + " agents");
  state_->advance(commands);
}
void Episode::fail(const std::string& why) {
  state_->result.ok = false;
  state_->result.failure = why;
  state_->finished = true;
}
std::span<const Vec2> Episode::world_positions() const {
  return state_->pos;
}
const std::vector<AgentResult>& Episode::agents() const {
  return state_->result.agents;
}
bool Episode::reached() const {
  return state_->reached_any;
}
const RunResult& Episode::result() {
  if (!state_->finished) throw Error("Episode::result: the episode is not over");
  state_->close();
  return state_->result;
}

RunResult simulate(const World& w, const SimOptions& o, Controller& controller,
                   const std::vector<Spawn>& spawns, uint64_t controller_seed) {
  Episode episode(w, o, spawns, controller_seed);
  controller.begin(episode.info());
  std::vector<Command> commands(spawns.size());
  while (!episode.finished()) {
    for (Command& c : commands) c = {};
    try {
      controller.step(episode.observations(), commands);
    } catch (const ControllerFailure& e) {
      episode.fail(e.what());
      break;
    }
    episode.advance(commands);
  }
  return episode.result();
}

void score_failed_run(RunResult& r, const World& world, const SimOptions& o,
                      const std::vector<Spawn>& spawns) {
  if (r.ok) return;
  const double never = o.never_time > 0 ? o.never_time : o.run_length;
  if (r.agents.empty()) {
    double sum = 0;
    for (const Spawn& s : spawns) sum += norm(s.position - world.source);
    r.avg_distance = spawns.empty() ? 0 : sum / double(spawns.size());
  }
  r.success = false;
  r.time_to_source = o.run_length;
  r.agents_time_to_source = never;
  r.path_efficiency = 0;
  r.run_length = o.run_length;
}

Json run_result_to_json(const RunResult& r) {
  Json agents = Json::array();
  for (const AgentResult& a : r.agents) {
    Json track = Json::array();
    for (Vec2 p : a.track) track.push_back({p.x, p.y});
    agents.push_back({{"spawn", {a.spawn.position.x, a.spawn.position.y, a.spawn.heading}},
                      {"reached", a.reached},
                      {"time_to_source", a.time_to_source},
                      {"avg_distance", a.avg_distance},
                      {"crashed", a.crashed},
                      {"crash_time", a.crash_time},
                      {"crash_reason", a.crash_reason},
                      {"path_length", a.path_length},
                      {"path_to_reach", a.path_to_reach},
                      {"shortest_path", a.shortest_path},
                      {"path_efficiency", a.path_efficiency},
                      {"min_distance", a.min_distance},
                      {"track", track}});
  }
  return {{"environment", r.environment},
          {"repeat", r.repeat},
          {"ok", r.ok},
          {"failure", r.failure},
          {"counted", r.counted},
          {"success", r.success},
          {"time_to_source", r.time_to_source},
          {"agents_time_to_source", r.agents_time_to_source},
          {"avg_distance", r.avg_distance},
          {"collisions", r.collisions},
          {"path_efficiency", r.path_efficiency},
          {"wall_seconds", r.wall_seconds},
          {"run_length", r.run_length},
          {"track_dt", r.track_dt},
          {"agents", agents}};
}

RunResult run_result_from_json(const Json& j) {
  RunResult r;
  r.environment = j.at("environment").get<std::string>();
  r.repeat = j.at("repeat").get<int>();
  r.ok = j.at("ok").get<bool>();
  r.failure = j.at("failure").get<std::string>();
  r.counted = j.value("counted", true);
  r.success = j.at("success").get<bool>();
  r.time_to_source = j.at("time_to_source").get<double>();
  r.agents_time_to_source = j.at("agents_time_to_source").get<double>();
  r.avg_distance = j.at("avg_distance").get<double>();
  r.collisions = j.at("collisions").get<int>();
  r.path_efficiency = j.at("path_efficiency").get<double>();
  r.wall_seconds = j.at("wall_seconds").get<double>();
  r.run_length = j.at("run_length").get<double>();
  r.track_dt = j.at("track_dt").get<double>();
  for (const Json& a : j.at("agents")) {
    AgentResult x;
    x.spawn = {{a.at("spawn")[0].get<double>(), a.at("spawn")[1].get<double>()},
               a.at("spawn")[2].get<double>()};
    x.reached = a.at("reached").get<bool>();
    x.time_to_source = a.at("time_to_source").get<double>();
    x.avg_distance = a.at("avg_distance").get<double>();
    x.crashed = a.at("crashed").get<bool>();
    x.crash_time = a.at("crash_time").get<double>();
    x.crash_reason = a.at("crash_reason").get<std::string>();
    x.path_length = a.at("path_length").get<double>();
    x.path_to_reach = a.at("path_to_reach").get<double>();
    x.shortest_path = a.at("shortest_path").get<double>();
    x.path_efficiency = a.at("path_efficiency").get<double>();
    x.min_distance = a.at("min_distance").get<double>();
    for (const Json& p : a.at("track")) x.track.push_back({p[0].get<double>(), p[1].get<double>()});
    r.agents.push_back(std::move(x));
  }
  return r;
}

}  // namespace autogdm
