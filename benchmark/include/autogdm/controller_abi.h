/* autogdm controller plug-in ABI, version 1 (docs/controller-protocol.md).
 *
 * A plug-in is a shared library exporting one function, autogdm_controller(), that returns a
 * table of function pointers. `autogdm bench --controller lib:PATH.so[:PARAMS.json]` loads it with
 * dlopen and runs each (environment, repeat) in its own child process, so a plug-in that crashes or
 * hangs fails only that run.
 *
 * Frames: each agent has its own odometry frame, fixed at take-off: origin at its start, axes along
 * its body (the agent keeps a constant yaw, as Sniffy Bug's drones do). Positions, velocities,
 * neighbours' positions and the wind are given in that frame; commands are velocities in it.
 * Lasers 0..3 look along body +x, +y, -x, -y. Nothing tells a controller where the source is.
 *
 * Plain C, no allocation across the boundary: the runner owns every array it passes in.
 */
#ifndef AUTOGDM_CONTROLLER_ABI_H
#define AUTOGDM_CONTROLLER_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define AUTOGDM_CONTROLLER_ABI_VERSION 1

typedef struct {
  int32_t id;  /* the other agent's index */
  double x, y; /* its position in the receiving agent's odometry frame, metres */
  double gas;  /* its latest gas reading, ppm */
} autogdm_neighbour;

typedef struct {
  int32_t agent;    /* 0 .. agents-1 */
  int32_t crashed;  /* 1 once the agent has crashed: it no longer moves, its command is ignored */
  double t;         /* simulated seconds since the start */
  double x, y;      /* own position (odometry), metres */
  double vx, vy;    /* own velocity (odometry), m/s */
  double laser[4];  /* ranges along body +x, +y, -x, -y, metres; laser_range when nothing is seen */
  double gas;       /* gas reading, ppm */
  int32_t has_wind; /* 1 when the anemometer is on */
  double wind[2];   /* horizontal wind in the body frame, m/s (0 without anemometer) */
  int32_t neighbour_count;
  const autogdm_neighbour* neighbours; /* the other agents that are still flying */
} autogdm_observation;

typedef struct {
  double vx, vy; /* desired velocity in the body frame, m/s; longer than speed is scaled down */
} autogdm_command;

typedef struct {
  int32_t agents;
  double dt;          /* seconds per step */
  double speed;       /* desired (and largest) speed, m/s */
  double run_length;  /* seconds */
  double laser_range; /* metres */
  uint64_t seed;      /* for the controller's own random draws; same for every controller */
  int32_t has_wind;
  const char* params_json; /* the PARAMS.json text, or "{}" */
} autogdm_run_info;

typedef struct {
  uint32_t abi_version; /* AUTOGDM_CONTROLLER_ABI_VERSION */
  const char* name;
  /* Optional: a JSON array [{"name":..,"default":..,"min":..,"max":..}] of the controller's
   * tunable parameters, so `autogdm evolve` can tune them. NULL when there are none. */
  const char* parameters_json;
  /* Called once per run. Returns the controller's state, or NULL after writing a message. */
  void* (*create)(const autogdm_run_info* info, char* error, size_t error_size);
  /* Called every step with all agents' observations; writes count commands. Returns 0, or
   * non-zero after writing a message (the run then fails with it). */
  int (*step)(void* state, const autogdm_observation* observations, int32_t count,
              autogdm_command* commands, char* error, size_t error_size);
  void (*destroy)(void* state);
} autogdm_controller_api;

/* The one symbol a plug-in exports. */
const autogdm_controller_api* autogdm_controller(void);

#ifdef __cplusplus
}
#endif

#endif
