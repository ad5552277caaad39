/* Test plug-ins that misbehave on purpose, one per MISBEHAVE value, to check that the benchmark
 * reports their runs as failed and carries on. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "autogdm/controller_abi.h"

typedef struct {
  int steps;
} counter;

static void* create(const autogdm_run_info* info, char* error, size_t error_size) {
  (void)info;
#if MISBEHAVE == 4
  snprintf(error, error_size, "refuses to start: no licence");
  return NULL;
#else
  (void)error;
  (void)error_size;
  return calloc(1, sizeof(counter));
#endif
}

static int step(void* state, const autogdm_observation* obs, int32_t count, autogdm_command* out,
                char* error, size_t error_size) {
  counter* c = state;
  (void)obs;
  for (int a = 0; a < count; ++a) out[a].vx = out[a].vy = 0;
  if (++c->steps < 20) return 0;
#if MISBEHAVE == 1
  volatile int* nowhere = NULL;
  *nowhere = 1; /* segfault */
#elif MISBEHAVE == 2
  for (;;) sleep(1000); /* hangs forever */
#elif MISBEHAVE == 3
  snprintf(error, error_size, "sensor model exploded");
  return 7;
#endif
  (void)error;
  (void)error_size;
  return 0;
}

static void destroy(void* state) {
  free(state);
}

const autogdm_controller_api* autogdm_controller(void) {
  static const autogdm_controller_api api = {
      AUTOGDM_CONTROLLER_ABI_VERSION, "misbehaving", NULL, create, step, destroy};
  return &api;
}
