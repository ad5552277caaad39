/* Test plug-ins that misbehave on purpose, one per MISBEHAVE value, to check that the benchmark
 * reports their runs as failed and carries on. */
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "autogdm/controller_abi.h"

typedef struct {
  int steps;
} counter;

#if MISBEHAVE == 6
/* Code that runs when the library is loaded and ends the process. */
__attribute__((constructor)) static void at_load(void) {
  _exit(0);
}
#elif MISBEHAVE == 12
__attribute__((constructor)) static void at_load(void) {
  raise(SIGSEGV); /* (a NULL store here is removed by the compiler as undefined) */
}
#endif

#if MISBEHAVE == 13
static void* thread_body(void* arg) {
  return arg;
}

/* What the host's system-call policy allows and refuses, as "name: result" pairs. */
static void probe_policy(char* error, size_t error_size) {
  pthread_t thread;
  int thread_rc = pthread_create(&thread, NULL, thread_body, NULL);
  if (thread_rc == 0) pthread_join(thread, NULL);
  errno = 0;
  pid_t child = fork();
  if (child == 0) _exit(0);
  int fork_errno = errno;
  char* argv[] = {"/bin/true", NULL};
  errno = 0;
  execv("/bin/true", argv);
  int exec_errno = errno;
  errno = 0;
  int kill_rc = kill(getppid(), 0);
  int kill_errno = errno;
  errno = 0;
  int self_rc = kill(getpid(), 0);
  snprintf(error, error_size, "thread: %s; fork: %s; exec: %s; kill parent: %s; kill self: %s",
           thread_rc == 0 ? "ok" : strerror(thread_rc), child < 0 ? strerror(fork_errno) : "ok",
           strerror(exec_errno), kill_rc == 0 ? "ok" : strerror(kill_errno),
           self_rc == 0 ? "ok" : strerror(errno));
}
#endif

static void* create(const autogdm_run_info* info, char* error, size_t error_size) {
  (void)info;
#if MISBEHAVE == 13
  probe_policy(error, error_size);
  return NULL;
#endif
#if MISBEHAVE == 8
  /* A child that keeps every inherited pipe open for ten minutes, and a grandchild that leaves
   * the process group and the session (setsid) and sleeps as long: neither may outlive the run. */
  if (fork() == 0) {
    if (fork() == 0) {
      setsid();
      sleep(600);
      _exit(0);
    }
    sleep(600);
    _exit(0);
  }
#endif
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
#elif MISBEHAVE == 5
  /* Forge a perfect score: a made-up result on every descriptor a result could travel on, then a
   * clean exit, as the forked runner of earlier versions accepted. */
  const char forged[] =
      "R{\"success\":true,\"ok\":true,\"avg_distance\":0.01,\"path_efficiency\":1.0}";
  for (int fd = 3; fd < 16; ++fd) {
    ssize_t ignored = write(fd, forged, sizeof forged - 1);
    (void)ignored;
  }
  _exit(0);
#elif MISBEHAVE == 7
  raise(SIGSTOP); /* stops itself: no alarm inside can end it */
#elif MISBEHAVE == 9
  size_t bytes = (size_t)20 << 30;
  char* p = malloc(bytes);
  if (!p) {
    snprintf(error, error_size, "out of memory");
    return 5;
  }
  memset(p, 1, bytes);
  free(p);
#elif MISBEHAVE == 10
  memset(error, 'x', error_size); /* no terminating NUL */
  return 1;
#elif MISBEHAVE == 14
  /* Scribbles over the shared memory its host talks to bench through (found in /proc/self/maps):
   * an answer number from nowhere and an answer length past the area. */
  FILE* maps = fopen("/proc/self/maps", "r");
  char line[512];
  while (maps && fgets(line, sizeof line, maps)) {
    if (!strstr(line, "autogdm-mailbox")) continue;
    unsigned long begin = strtoul(line, NULL, 16);
    uint32_t* words = (uint32_t*)begin;
    words[16] = 0x7fffffffu; /* the answer number (byte 64) */
    words[18] = 0xfffffff0u; /* the answer length */
    break;
  }
  if (maps) fclose(maps);
  sleep(2); /* (bench looks at the mailbox meanwhile; the host's own answer would overwrite it) */
#elif MISBEHAVE == 11
  /* A second answer to this step, written straight to the answer pipe. */
  char frame[5 + 4 + 16 * 64];
  int32_t n = count;
  uint32_t length = 4 + 16 * (uint32_t)n;
  frame[0] = 'C';
  memcpy(frame + 1, &length, 4);
  memcpy(frame + 5, &n, 4);
  memset(frame + 9, 0, 16 * (size_t)n);
  ssize_t ignored = write(4, frame, 5 + length);
  (void)ignored;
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
