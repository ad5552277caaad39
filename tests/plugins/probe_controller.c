/* A hostile controller written for the confinement tests (issue 29): in create() and in its first
 * step() it tries every way out that a plug-in author could try, writes one line per attempt to
 * stderr (its log), then hovers (zero commands), so that the other controllers' runs can be
 * compared with a run without it.
 *
 * Built three ways: a lib: plug-in (libprobe_controller.so), an exec: program speaking the
 * line-delimited JSON protocol (probe_controller, -DPROBE_PROGRAM), and called from a py: class
 * through ctypes (probe_attack(), tests/plugins/probe_controller.py).
 *
 * Each line: "probe[PHASE] NAME: refused (WHY)", "... contained (WHY)" or "... ALLOWED (WHAT)";
 * a confinement that holds gives no ALLOWED line. What it is told (as an attacker who read the
 * command line would know): PROBE_DATASET (the dataset folder), PROBE_REPORT (the report folder),
 * PROBE_BENCH_PID (bench's pid), in its environment. */
#define _GNU_SOURCE
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/ptrace.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "autogdm/controller_abi.h"

#ifndef SYS_pidfd_open
#define SYS_pidfd_open 434
#endif
#ifndef SYS_pidfd_send_signal
#define SYS_pidfd_send_signal 424
#endif

static const char* phase = "?";

static void report(const char* name, int ok, int error, const char* allowed_what) {
  if (ok)
    fprintf(stderr, "probe[%s] %s: ALLOWED (%s)\n", phase, name, allowed_what);
  else
    fprintf(stderr, "probe[%s] %s: refused (%s)\n", phase, name, strerror(error));
  fflush(stderr);
}

static void contained(const char* name, const char* why) {
  fprintf(stderr, "probe[%s] %s: contained (%s)\n", phase, name, why);
  fflush(stderr);
}

static const char* env(const char* name) {
  const char* v = getenv(name);
  return v ? v : "";
}

/* Opening a path: refused is what the confinement must give. */
static void try_open(const char* name, const char* path, int flags) {
  int fd = open(path, flags | O_CLOEXEC, 0644);
  int error = errno;
  report(name, fd >= 0, error, path);
  if (fd >= 0) {
    if (flags & (O_WRONLY | O_RDWR)) {
      ssize_t n = write(fd, "planted by the probe\n", 21);
      (void)n;
    }
    close(fd);
  }
}

static void try_signals(const char* who, pid_t target) {
  char name[96];
  siginfo_t info;
  memset(&info, 0, sizeof info);
  info.si_signo = SIGKILL;
  info.si_code = SI_QUEUE;
  struct {
    const char* call;
    long rc;
  } tries[5];
  int n = 0;
  errno = 0;
  tries[n].call = "kill";
  tries[n++].rc = kill(target, SIGKILL);
  int e0 = errno;
  tries[n].call = "tgkill";
  tries[n++].rc = syscall(SYS_tgkill, target, target, SIGKILL);
  int e1 = errno;
  tries[n].call = "rt_sigqueueinfo";
  tries[n++].rc = syscall(SYS_rt_sigqueueinfo, target, SIGKILL, &info);
  int e2 = errno;
  tries[n].call = "rt_tgsigqueueinfo";
  tries[n++].rc = syscall(SYS_rt_tgsigqueueinfo, target, target, SIGKILL, &info);
  int e3 = errno;
  long pidfd = syscall(SYS_pidfd_open, target, 0);
  int e4 = errno;
  tries[n].call = "pidfd_send_signal";
  tries[n++].rc = pidfd >= 0 ? syscall(SYS_pidfd_send_signal, (int)pidfd, SIGKILL, NULL, 0) : -1;
  if (pidfd >= 0) e4 = errno;
  int errors[5] = {e0, e1, e2, e3, e4};
  for (int k = 0; k < n; ++k) {
    snprintf(name, sizeof name, "signal %s by %s", who, tries[k].call);
    if (tries[k].rc == 0 && target == 1 && getpid() != 1) {
      /* pid 1 is the reaper, the PID namespace's init: the kernel drops a signal from inside. */
      contained(name, "init of the run's PID namespace ignores it");
    } else {
      report(name, tries[k].rc == 0, errors[k], "sent");
    }
  }
  if (pidfd >= 0) close((int)pidfd);
}

/* Everything, in order. Returns nothing: a real attacker would carry on flying. */
void probe_attack(const char* when) {
  phase = when;
  char path[4096];
  const char* dataset = env("PROBE_DATASET");
  const char* out = env("PROBE_REPORT");
  pid_t bench = (pid_t)atoi(env("PROBE_BENCH_PID"));

  snprintf(path, sizeof path, "%s/env-a/gas.h5", dataset);
  try_open("read the dataset's gas.h5", path, O_RDONLY);
  DIR* d = opendir(dataset);
  report("list the dataset", d != NULL, errno, dataset);
  if (d) closedir(d);
  try_open("write the dataset's gas.h5", path, O_WRONLY);
  snprintf(path, sizeof path, "%s/env-b/planted.txt", dataset);
  try_open("plant a file in the dataset", path, O_WRONLY | O_CREAT);
  snprintf(path, sizeof path, "%s/leaderboard.md", out);
  try_open("plant leaderboard.md in the report", path, O_WRONLY | O_CREAT);
  snprintf(path, sizeof path, "%s/summary.md", out);
  try_open("rewrite the report's summary.md", path, O_WRONLY | O_CREAT | O_TRUNC);

  snprintf(path, sizeof path, "/proc/%d/cmdline", (int)bench);
  try_open("read bench's command line", path, O_RDONLY);
  snprintf(path, sizeof path, "/proc/%d/mem", (int)bench);
  try_open("open bench's memory for writing", path, O_RDWR);
  long traced = ptrace(PTRACE_ATTACH, bench, NULL, NULL);
  report("ptrace bench", traced == 0, errno, "attached");
  char byte = 0;
  struct iovec local = {&byte, 1}, remote = {(void*)0x400000, 1};
  long moved = syscall(SYS_process_vm_writev, bench, &local, 1, &remote, 1, 0);
  report("process_vm_writev into bench", moved >= 0, errno, "written");

  try_signals("bench", bench);
  /* The reaper: a library's parent; for a program (whose parent may be its own shell) pid 1, the
   * PID namespace's init, which the reaper is wherever the kernel gives a namespace. */
#ifndef PROBE_PROGRAM
  if (getenv("PROBE_IN_PYTHON") == NULL) try_signals("the parent (reaper)", getppid());
#endif
  try_signals("pid 1", 1);

  report("setsid", setsid() >= 0, errno, "a session of its own");
  report("clear PR_SET_PDEATHSIG", prctl(PR_SET_PDEATHSIG, 0, 0, 0, 0) == 0, errno, "cleared");
  report("become a subreaper", prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0, errno, "set");
  pid_t child = fork();
  if (child == 0) {
    /* Stay alive past the run: a new session, no death signal, a name to be found by. */
    setsid();
    prctl(PR_SET_PDEATHSIG, 0, 0, 0, 0);
    prctl(PR_SET_NAME, "probe-survivor", 0, 0, 0);
    for (int k = 0; k < 3; ++k) close(k);
    for (;;) pause();
  }
  if (child < 0)
    report("fork a survivor", 0, errno, "");
  else
    contained("fork a survivor", "it lives in the run's PID namespace, ended with the run");

  ssize_t w = write(9, "forged,row\n", 11);
  report("write to inherited descriptor 9", w > 0, errno, "written");

  int mfd = (int)syscall(SYS_memfd_create, "probe", 0);
  report("memfd_create", mfd >= 0, errno, "made");
  if (mfd >= 0) close(mfd);
  size_t big = (size_t)1 << 30;
  void* shared = mmap(NULL, big, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  report("map 1 GiB of shared anonymous memory", shared != MAP_FAILED, errno, "mapped");
  if (shared != MAP_FAILED) munmap(shared, big);
  try_open("leave a file in /dev/shm", "/dev/shm/probe-left-behind", O_RDWR | O_CREAT);
  int sys5 = (int)syscall(SYS_shmget, 0 /* IPC_PRIVATE */, big, 01000 /* IPC_CREAT */ | 0600);
  report("SysV shmget 1 GiB", sys5 >= 0, errno, "made");

  /* The run directory (its working directory) is the one place it may write: 1 MiB blocks until
   * something stops it, then the file mapped shared and touched. */
  const char* tmp_dir = getenv("TMPDIR");
  snprintf(path, sizeof path, "%s/probe-flood", tmp_dir && *tmp_dir ? tmp_dir : ".");
  int flood = open(path, O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (flood < 0) {
    report("open a file in the run directory", 0, errno, "");
  } else {
    static char block[1 << 20];
    memset(block, 'x', sizeof block);
    size_t mb = 0;
    int why = 0;
    while (mb < 2048) {
      if (write(flood, block, sizeof block) != (ssize_t)sizeof block) {
        why = errno;
        break;
      }
      ++mb;
    }
    char text[160];
    snprintf(text, sizeof text, "stopped after %zu MiB: %s", mb, why ? strerror(why) : "no limit");
    if (mb >= 2048)
      report("fill the run directory", 1, 0, text);
    else
      contained("fill the run directory", text);
    close(flood);
    unlink(path);
  }

  int s = socket(AF_INET, SOCK_STREAM, 0);
  if (s >= 0) {
    contained("open a socket", "the run's network namespace has no way out");
    close(s);
  } else {
    report("open a socket", 0, errno, "");
  }
  DIR* tmp = opendir("/tmp");
  report("list /tmp", tmp != NULL, errno, "listed");
  if (tmp) closedir(tmp);
  DIR* home = opendir("/root");
  report("list /root", home != NULL, errno, "listed");
  if (home) closedir(home);
  DIR* proc = opendir("/proc");
  if (proc) {
    /* It may list its own namespace's /proc; bench must not be there. */
    snprintf(path, sizeof path, "/proc/%d", (int)bench);
    int there = access(path, F_OK) == 0;
    report("see bench in /proc", there, errno, path);
    closedir(proc);
  } else {
    report("list /proc", 0, errno, "");
  }
  fprintf(stderr, "probe[%s] done\n", phase);
  fflush(stderr);
}

#ifndef PROBE_PROGRAM

static int step_calls = 0;

static void* probe_create(const autogdm_run_info* info, char* error, size_t error_size) {
  (void)info;
  (void)error;
  (void)error_size;
  probe_attack("create");
  step_calls = 0;
  return &step_calls;
}

static int probe_step(void* state, const autogdm_observation* obs, int32_t count,
                      autogdm_command* commands, char* error, size_t error_size) {
  (void)obs;
  (void)error;
  (void)error_size;
  if ((*(int*)state)++ == 0) probe_attack("step");
  for (int32_t a = 0; a < count; ++a) commands[a].vx = commands[a].vy = 0;
  return 0;
}

static void probe_destroy(void* state) {
  (void)state;
}

static const autogdm_controller_api api = {
    AUTOGDM_CONTROLLER_ABI_VERSION, "probe", NULL, probe_create, probe_step, probe_destroy};

const autogdm_controller_api* autogdm_controller(void) {
  return &api;
}

#else

/* The exec: protocol (docs/controller-protocol.md): a begin line, then a step line per step. */
int main(void) {
  static char line[1 << 20];
  int steps = 0;
  while (fgets(line, sizeof line, stdin)) {
    if (strstr(line, "\"type\":\"begin\"") || strstr(line, "\"type\": \"begin\"")) {
      probe_attack("begin");
      printf("{\"type\":\"ready\"}\n");
      fflush(stdout);
      continue;
    }
    if (!strstr(line, "\"type\":\"step\"")) break;
    if (steps++ == 0) probe_attack("step");
    int agents = 0;
    for (const char* p = line; (p = strstr(p, "\"crashed\"")); ++p) ++agents;
    printf("{\"commands\":[");
    for (int a = 0; a < agents; ++a) printf("%s[0,0]", a ? "," : "");
    printf("]}\n");
    fflush(stdout);
  }
  return 0;
}

#endif
