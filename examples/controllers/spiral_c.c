/* An autogdm bench controller as a shared library (the lib: plug-in kind), in plain C.
 *
 *   cc -shared -fPIC -O2 -I benchmark/include spiral_c.c -o libspiral.so -lm
 *   autogdm bench --dataset DIR --controller lib:./libspiral.so --out R
 *
 * (the build makes it as build/examples/libspiral_controller.so). Strategy: each agent flies an
 * outward square spiral from its start, so the swarm sweeps the space around it; on a wall it
 * turns to the next side early; once it smells gas above `threshold` it stops spiralling and
 * heads to the best place it has smelled (and hovers there). Parameters come from PARAMS.json:
 * {"threshold": 1.0, "leg": 0.6}.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "autogdm/controller_abi.h"

typedef struct {
  int side;         /* 0..3: which laser direction the current leg flies */
  double leg_start; /* odometry distance along the leg at its start */
  double leg_length;
  double start_x, start_y;
  double best_gas, best_x, best_y;
} agent_state;

typedef struct {
  int agents;
  double speed, threshold, leg;
  agent_state* agent;
} spiral;

/* A tiny reader for {"name": number} objects: enough for this example's two parameters. */
static double param(const char* json, const char* name, double fallback) {
  char key[64];
  snprintf(key, sizeof key, "\"%s\"", name);
  const char* at = strstr(json, key);
  if (!at) return fallback;
  at = strchr(at + strlen(key), ':');
  return at ? strtod(at + 1, NULL) : fallback;
}

static void* create(const autogdm_run_info* info, char* error, size_t error_size) {
  spiral* s = calloc(1, sizeof *s);
  if (!s) {
    snprintf(error, error_size, "out of memory");
    return NULL;
  }
  s->agents = info->agents;
  s->speed = info->speed;
  s->threshold = param(info->params_json, "threshold", 1.0);
  s->leg = param(info->params_json, "leg", 0.6);
  if (s->leg <= 0) {
    snprintf(error, error_size, "leg must be positive");
    free(s);
    return NULL;
  }
  s->agent = calloc((size_t)info->agents, sizeof *s->agent);
  for (int a = 0; a < info->agents; ++a) {
    s->agent[a].side = a % 4; /* spread the agents' first legs */
    s->agent[a].leg_length = s->leg;
    s->agent[a].best_gas = -1;
  }
  return s;
}

static int step(void* state, const autogdm_observation* obs, int32_t count, autogdm_command* out,
                char* error, size_t error_size) {
  spiral* s = state;
  static const double dir[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  if (count != s->agents) {
    snprintf(error, error_size, "expected %d agents, got %d", s->agents, count);
    return 1;
  }
  for (int a = 0; a < count; ++a) {
    const autogdm_observation* o = &obs[a];
    agent_state* g = &s->agent[a];
    out[a].vx = out[a].vy = 0;
    if (o->crashed) continue;
    if (o->gas > g->best_gas) {
      g->best_gas = o->gas;
      g->best_x = o->x;
      g->best_y = o->y;
    }
    if (g->best_gas > s->threshold) {
      double dx = g->best_x - o->x, dy = g->best_y - o->y, d = hypot(dx, dy);
      if (d > 0.2 && o->laser[fabs(dx) > fabs(dy) ? (dx > 0 ? 0 : 2) : (dy > 0 ? 1 : 3)] > 0.5) {
        out[a].vx = dx / d * s->speed;
        out[a].vy = dy / d * s->speed;
      }
      continue;
    }
    double along = (o->x - g->start_x) * dir[g->side][0] + (o->y - g->start_y) * dir[g->side][1];
    if (along >= g->leg_length || o->laser[g->side] < 0.6) {
      /* Next side, one leg longer every second turn: an outward square spiral. */
      g->side = (g->side + 1) % 4;
      if (g->side % 2 == 0) g->leg_length += s->leg;
      g->start_x = o->x;
      g->start_y = o->y;
    }
    out[a].vx = dir[g->side][0] * s->speed;
    out[a].vy = dir[g->side][1] * s->speed;
  }
  return 0;
}

static void destroy(void* state) {
  spiral* s = state;
  free(s->agent);
  free(s);
}

const autogdm_controller_api* autogdm_controller(void) {
  static const autogdm_controller_api api = {
      AUTOGDM_CONTROLLER_ABI_VERSION,
      "spiral-c",
      "[{\"name\": \"threshold\", \"default\": 1.0, \"min\": 0, \"max\": 100},"
      " {\"name\": \"leg\", \"default\": 0.6, \"min\": 0.1, \"max\": 3}]",
      create,
      step,
      destroy};
  return &api;
}
