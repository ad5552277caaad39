#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "autogdm/formats/error.hpp"
#include "sim/vec2.hpp"

namespace autogdm {

// What a controller sees and returns: the same information as the C ABI and the exec: protocol
// (benchmark/include/autogdm/controller_abi.h, docs/controller-protocol.md). Everything is in the
// agent's own odometry frame (origin at its start, axes along its constant-yaw body).
struct Neighbour {
  int id = 0;
  Vec2 position;  // in the receiving agent's frame
  double gas = 0;
};

struct Observation {
  int agent = 0;
  bool crashed = false;
  double t = 0;
  Vec2 position, velocity;
  std::array<double, 4> laser{};  // body +x, +y, -x, -y
  double gas = 0;
  bool has_wind = false;
  Vec2 wind;  // body frame
  std::vector<Neighbour> neighbours;
};

struct Command {
  Vec2 velocity;  // body frame
};

// Where an agent started in the arena's frame (origin at the centre of the arena's bounding box,
// axes as the world's). Sniffy Bug's code uses the global frame (random waypoints drawn in the
// arena's bounds, an initial goal at the origin); controllers that keep to odometry ignore it.
struct ArenaPose {
  Vec2 position;
  double yaw = 0;  // radians, counter-clockwise from +x
};

struct RunInfo {
  int agents = 3;
  double dt = 0.1;
  double speed = 0.5;
  double run_length = 100;
  double laser_range = 4;
  uint64_t seed = 1;
  bool has_wind = false;
  Vec2 arena_half_size{5, 5};     // half the arena's bounding box, m
  std::vector<ArenaPose> starts;  // per agent
};

// A controller drives all agents of a swarm; it keeps one state per agent and must decide each
// agent's command only from that agent's observation (which includes its neighbours' messages).
class Controller {
 public:
  virtual ~Controller() = default;
  // Starts a run: all earlier state is dropped.
  virtual void begin(const RunInfo& info) = 0;
  virtual void step(std::span<const Observation> observations, std::span<Command> commands) = 0;
  // Ends a run that finished (an exec: process exits, a py: class's end() is called); optional.
  virtual void end() {}
};

// A controller that misbehaved (a plug-in's crash, time-out or malformed answer): its run fails
// with this message while the benchmark goes on.
class ControllerFailure : public Error {
 public:
  using Error::Error;
};

}  // namespace autogdm
