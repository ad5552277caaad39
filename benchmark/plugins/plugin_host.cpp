// autogdm-plugin-host [--run-dir DIR] [--read PATH]... LIB.so MEMORY_MB LOG_MB CPU_S: the process
// a lib: plug-in runs in. autogdm bench starts one per run (and one to check the library when the
// spec is parsed); the library is loaded here, never in bench, so nothing it does (code run at
// load, crashes, hangs, stray writes, forks) can touch bench or the scores: bench simulates, this
// process only turns observations into commands (host_protocol.hpp). fd 3 carries requests, fd 4
// answers (the hello, errors), fd 5 is the shared memory the run's messages travel through
// (host_mailbox.hpp); stdout and stderr go to the run's log; every other descriptor is closed.
//
// autogdm-plugin-host [--run-dir DIR] [--read PATH]... --exec MEMORY_MB LOG_MB CPU_S COMMAND: runs
// an exec: controller's command (/bin/sh -c COMMAND) the same way, its stdin, stdout and stderr
// those of this process.
//
// Either way the plug-in is confined (confinement.hpp): namespaces of its own (PID, mount,
// network, IPC; a user namespace when not root), a reaper as the PID namespace's init, a
// size-limited tmpfs over DIR (the run directory bench made, its only writable place), nobody's
// uid and no capabilities, Landlock file rules (the system's folders, the plug-in's own files, the
// --read paths) and a closed seccomp policy (seccomp_policy.hpp). The reaper runs no plug-in code:
// it forks the worker (the library's host, or the shell); when the worker ends, or bench sends
// SIGTERM, or bench dies, it kills every descendant and ends, and with it the namespace; this
// process then exits as the worker did (the same status or signal), so bench reads the worker's
// fate from it. Where the kernel offers no PID namespace this process is the reaper itself, a
// child subreaper (PR_SET_CHILD_SUBREAPER) that finds descendants which left the process group or
// the session and kills them level by level.
#include <dirent.h>
#include <dlfcn.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "autogdm/controller_abi.h"
#include "confinement.hpp"
#include "host_mailbox.hpp"
#include "host_protocol.hpp"
#include "seccomp_policy.hpp"

using namespace autogdm::host;

namespace {

constexpr int kRequests = 3, kAnswers = 4, kMailbox = 5;

bool write_all(const std::string& s) {
  const char* p = s.data();
  size_t left = s.size();
  while (left > 0) {
    ssize_t n = write(kAnswers, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    left -= size_t(n);
  }
  return true;
}

bool read_exact(char* p, size_t n) {
  while (n > 0) {
    ssize_t got = read(kRequests, p, n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    p += got;
    n -= size_t(got);
  }
  return true;
}

[[noreturn]] void fail(const std::string& message) {
  write_all(Writer('E').str(message).finish());
  _exit(0);
}

void limit(int resource, unsigned long long bytes) {
  rlimit r{bytes, bytes};
  setrlimit(resource, &r);
}

// The pids of this process's children, from /proc (every process's stat names its parent).
std::vector<pid_t> children() {
  std::vector<pid_t> out;
  DIR* proc = opendir("/proc");
  if (!proc) return out;
  const pid_t self = getpid();
  while (dirent* entry = readdir(proc)) {
    if (entry->d_name[0] < '1' || entry->d_name[0] > '9') continue;
    char path[300], text[512];
    snprintf(path, sizeof path, "/proc/%s/stat", entry->d_name);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    ssize_t n = read(fd, text, sizeof text - 1);
    close(fd);
    if (n <= 0) continue;
    text[n] = '\0';
    // "pid (comm) state ppid ...": comm may hold spaces and parentheses; the last ')' ends it.
    const char* close_paren = strrchr(text, ')');
    if (!close_paren) continue;
    char state = 0;
    int parent = 0;
    if (sscanf(close_paren + 1, " %c %d", &state, &parent) == 2 && parent == self)
      out.push_back(pid_t(atoi(entry->d_name)));
  }
  closedir(proc);
  return out;
}

// Kills every descendant: the children, then the orphans they leave (which become ours), until
// none is left. Reaps them all; returns the worker's wait status if it was among them.
void kill_descendants(pid_t worker, int* worker_status, bool* worker_done) {
  for (int round = 0; round < 10000; ++round) {
    std::vector<pid_t> found = children();
    if (found.empty()) return;
    for (pid_t pid : found) kill(pid, SIGKILL);
    for (pid_t pid : found) {
      int status = 0;
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      if (pid == worker && !*worker_done) {
        *worker_status = status;
        *worker_done = true;
      }
    }
  }
}

// Runs `work` in a child and reaps, as described at the top; returns the worker's wait status
// (or 1 << 8, an exit status of 1, when it was never known).
template <class Work>
int supervise(Work work) {
  prctl(PR_SET_CHILD_SUBREAPER, 1);
  prctl(PR_SET_DUMPABLE, 0);
  signal(SIGCHLD, SIG_DFL);  // (an ignored SIGCHLD, if inherited, would reap behind our back)
  sigset_t handled, previous;
  sigemptyset(&handled);
  for (int sig : {SIGCHLD, SIGTERM, SIGINT, SIGHUP}) sigaddset(&handled, sig);
  sigprocmask(SIG_BLOCK, &handled, &previous);
  const pid_t reaper = getpid();
  pid_t worker = fork();
  if (worker < 0) return 1 << 8;
  if (worker == 0) {
    sigprocmask(SIG_SETMASK, &previous, nullptr);
    prctl(PR_SET_PDEATHSIG, SIGKILL);  // the reaper gone (killed by bench): go too
    if (getppid() != reaper) _exit(1);
    work();
    _exit(1);
  }
  // The reaper keeps no end of the worker's pipes: the worker's exit closes them.
  int null_fd = open("/dev/null", O_RDWR | O_CLOEXEC);
  for (int fd = 0; fd < 3; ++fd) dup2(null_fd, fd);
  close_range(3, ~0U, CLOSE_RANGE_CLOEXEC);  // (the status pipe to the host stays open)
  int status = 1 << 8;
  bool done = false;
  for (;;) {
    siginfo_t info;
    int sig = sigwaitinfo(&handled, &info);
    if (sig < 0) continue;
    if (sig == SIGCHLD) {
      // Reap what ended (the worker, or orphans that finished on their own).
      for (;;) {
        int s = 0;
        pid_t pid = waitpid(-1, &s, WNOHANG);
        if (pid <= 0) break;
        if (pid == worker) {
          status = s;
          done = true;
        }
      }
      if (!done) continue;
    }
    break;  // the worker ended, or bench asked us to stop
  }
  kill_descendants(worker, &status, &done);
  return status;
}

// Ends this process as the worker ended: the same exit status, or the same signal.
[[noreturn]] void end_as(int status) {
  if (WIFSIGNALED(status)) {
    signal(WTERMSIG(status), SIG_DFL);
    sigset_t all;
    sigfillset(&all);
    sigprocmask(SIG_UNBLOCK, &all, nullptr);
    prctl(PR_SET_PDEATHSIG, 0);
    raise(WTERMSIG(status));
  }
  _exit(WIFEXITED(status) ? WEXITSTATUS(status) : 1);
}

// Runs `work` confined (confinement.hpp): in namespaces of its own where the kernel allows them,
// under a reaper that is the PID namespace's init. Never returns.
template <class Work>
[[noreturn]] void confine_and_run(const std::string& run_dir, unsigned long long run_dir_mb,
                                  std::string& notes, Work work) {
  prctl(PR_SET_PDEATHSIG, SIGTERM);  // bench died: clean up all the same
  if (getppid() == 1) _exit(1);
  Namespaces ns = enter_namespaces(notes);  // (while /proc/self/uid_map is still writable)
  prctl(PR_SET_DUMPABLE, 0);
  if (!ns.pid) {
    // No PID namespace: this process is the reaper, as a child subreaper.
    bool tmpfs = private_mounts(ns, run_dir, run_dir_mb, notes);
    (void)tmpfs;
    end_as(supervise([&] { work(ns); }));
  }
  int status_pipe[2];
  if (pipe2(status_pipe, O_CLOEXEC) != 0) _exit(1);
  sigset_t handled;
  sigemptyset(&handled);
  for (int sig : {SIGCHLD, SIGTERM, SIGINT, SIGHUP}) sigaddset(&handled, sig);
  sigprocmask(SIG_BLOCK, &handled, nullptr);
  pid_t init = fork();
  if (init < 0) _exit(1);
  if (init == 0) {
    close(status_pipe[0]);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    private_mounts(ns, run_dir, run_dir_mb, notes);
    int status = supervise([&] { work(ns); });
    ssize_t written = write(status_pipe[1], &status, sizeof status);
    (void)written;
    _exit(0);  // the kernel ends whatever is left in the namespace
  }
  close(status_pipe[1]);
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // bench died: this, the init and the namespace go at once
  int null_fd = open("/dev/null", O_RDWR | O_CLOEXEC);
  for (int fd = 0; fd < 3; ++fd) dup2(null_fd, fd);
  for (;;) {
    siginfo_t info;
    int sig = sigwaitinfo(&handled, &info);
    if (sig < 0) continue;
    if (sig != SIGCHLD) kill(init, SIGKILL);  // bench asked us to stop: the whole namespace
    int s = 0;
    if (waitpid(init, &s, WNOHANG) == init) break;
  }
  int status = 1 << 8;
  if (read(status_pipe[0], &status, sizeof status) != ssize_t(sizeof status)) status = SIGKILL;
  end_as(status);
}

void apply_limits(const char* memory_text, const char* log_text, const char* cpu_text) {
  unsigned long long memory_mb = std::strtoull(memory_text, nullptr, 10);
  unsigned long long log_mb = std::strtoull(log_text, nullptr, 10);
  unsigned long long cpu_s = std::strtoull(cpu_text, nullptr, 10);
  // Allocated memory, not address space: runtimes that reserve large ranges they never touch
  // (JVMs, V8) still start.
  if (memory_mb > 0) limit(RLIMIT_DATA, memory_mb << 20);
  if (log_mb > 0) limit(RLIMIT_FSIZE, log_mb << 20);
  if (cpu_s > 0) {
    // A backstop behind bench's wall-clock limits (a plug-in's threads can spend CPU faster than
    // the clock runs): SIGXCPU at the soft limit, SIGKILL a second later.
    rlimit r{cpu_s, cpu_s + 1};
    setrlimit(RLIMIT_CPU, &r);
  }
}

// The run's messages: through the shared memory bench gave as descriptor 5 (host_mailbox.hpp),
// or through the pipes when there is none (or a message does not fit its area).
class Channel {
 public:
  // Maps the mailbox (and closes its descriptor, so the plug-in inherits nothing of it).
  void open_mailbox() {
    struct stat st {};
    if (fstat(kMailbox, &st) != 0) return;
    void* m = mmap(nullptr, kMailboxBytes, PROT_READ | PROT_WRITE, MAP_SHARED, kMailbox, 0);
    close(kMailbox);
    if (m == MAP_FAILED) fail(std::string("cannot map the shared memory: ") + strerror(errno));
    box_ = Mailbox::over(m);
  }

  // The next request as its tag and payload; false when bench has gone or sent nonsense.
  bool receive(char& tag, std::string& payload) {
    if (box_.header) {
      MailboxHeader& h = *box_.header;
      if (!spin_until_changed(h.request, seen_, spin_budget(std::chrono::microseconds(100))))
        while (!sleep_while(h.request, seen_, h.host_sleeping, nullptr)) {
        }
      seen_ = h.request.load(std::memory_order_acquire);
      const uint32_t bytes = h.request_bytes.load(std::memory_order_relaxed);
      if (bytes != kViaPipe) {
        if (bytes < 5 || bytes > kMailboxArea) return false;
        uint32_t length;
        std::memcpy(&length, box_.request_area + 1, 4);
        if (length != bytes - 5) return false;
        tag = box_.request_area[0];
        payload.assign(box_.request_area + 5, length);
        return true;
      }
    }
    char header[5];
    if (!read_exact(header, 5)) return false;  // bench closed the pipe
    uint32_t length;
    std::memcpy(&length, header + 1, 4);
    if (length > kMaxMessage) return false;
    payload.assign(length, '\0');
    if (!read_exact(payload.data(), length)) return false;
    tag = header[0];
    return true;
  }

  // Answers the last request; false when bench has gone.
  bool answer(const std::string& framed) {
    if (!box_.header) return write_all(framed);
    MailboxHeader& h = *box_.header;
    bool fits = framed.size() <= kMailboxArea;
    if (fits) std::memcpy(box_.answer_area, framed.data(), framed.size());
    h.answer_bytes.store(fits ? uint32_t(framed.size()) : kViaPipe, std::memory_order_relaxed);
    post(h.answer, seen_, h.bench_sleeping);  // (posted before a pipe write: bench reads it then)
    return fits || write_all(framed);
  }

 private:
  Mailbox box_;
  uint32_t seen_ = 0;  // the number of the last request taken
};

int host_library(const char* library, Channel& channel);

}  // namespace

namespace {

// The command line: [--run-dir DIR] [--read PATH]... then LIB MEMORY_MB LOG_MB CPU_S, or
// --exec MEMORY_MB LOG_MB CPU_S COMMAND.
struct Arguments {
  bool exec_mode = false;
  std::string run_dir;
  std::vector<std::string> reads;
  std::vector<char*> positional;
};

bool parse(int argc, char** argv, Arguments& a) {
  int k = 1;
  for (; k + 1 < argc; k += 2) {
    if (std::strcmp(argv[k], "--run-dir") == 0)
      a.run_dir = argv[k + 1];
    else if (std::strcmp(argv[k], "--read") == 0)
      a.reads.emplace_back(argv[k + 1]);
    else
      break;
  }
  if (k < argc && std::strcmp(argv[k], "--exec") == 0) {
    a.exec_mode = true;
    ++k;
  }
  for (; k < argc; ++k) a.positional.push_back(argv[k]);
  return a.positional.size() == 4;
}

// The worker's last steps before the plug-in's code: privileges, file rules, system calls.
// Writes what could not be done into the log (stderr); refuses to go on only where the
// privileges could not be dropped.
void lock_down(const Arguments& a, const Namespaces& ns, std::string& notes, Policy policy,
               const std::vector<PathRule>& extra) {
  setsid();  // a session and process group of its own, inside the run's namespaces
  std::string failed = drop_privileges();
  if (!failed.empty()) {
    dprintf(2, "autogdm-plugin-host: %s; the plug-in is not run\n", failed.c_str());
    _exit(126);
  }
  if (!a.run_dir.empty() && chdir(a.run_dir.c_str()) != 0)
    notes += std::string("cannot enter the run directory (") + strerror(errno) + "); ";
  std::vector<PathRule> rules = base_rules(a.run_dir);
  for (const std::string& r : a.reads) rules.push_back({r, kLlRead | kLlExecute});
  rules.insert(rules.end(), extra.begin(), extra.end());
  restrict_files(rules, notes);
  uint32_t self = policy == Policy::kProgram && ns.pid ? 0 : uint32_t(getpid());
  if (int error = install_policy(policy, self); error != 0)
    notes += std::string("no system-call policy (seccomp: ") +
             (error == ENOSYS ? "no filter for this architecture" : strerror(error)) + "); ";
  if (!notes.empty())
    dprintf(2, "autogdm-plugin-host: confinement incomplete: %s\n", notes.c_str());
}

// The library copied into the run directory (read there by the worker, whoever it runs as, and
// nothing else of the folder it came from); the original path when there is no run directory.
std::string copy_library(const std::string& library, const std::string& run_dir) {
  if (run_dir.empty()) return library;
  int in = open(library.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (in < 0) fail("cannot read " + library + ": " + strerror(errno));
  struct stat st {};
  if (fstat(in, &st) != 0 || !S_ISREG(st.st_mode)) fail(library + " is not a regular file");
  std::string base = library.substr(library.rfind('/') + 1);
  std::string copy = run_dir + "/" + (base.empty() ? std::string("plugin.so") : base);
  int out = open(copy.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (out < 0)
    fail("cannot copy the library into the run directory: " + std::string(strerror(errno)));
  char buffer[65536];
  for (;;) {
    ssize_t n = read(in, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail("cannot read " + library + ": " + strerror(errno));
    if (n == 0) break;
    if (write(out, buffer, size_t(n)) != n)
      fail(
          "cannot copy the library into the run directory (is it larger than the run "
          "directory's limit?)");
  }
  close(in);
  close(out);
  return copy;
}

}  // namespace

// autogdm-plugin-host --check: what of the confinement this kernel gives, tried in a throw-away
// child; prints what is missing (nothing when all of it holds) and exits 0.
int check_confinement() {
  int out[2];
  if (pipe(out) != 0) return 1;
  pid_t child = fork();
  if (child == 0) {
    close(out[0]);
    std::string notes;
    Namespaces ns = enter_namespaces(notes);
    auto rest = [&] {
      if (ns.pid || ns.mount) private_mounts(ns, "", 0, notes);
      if (restrict_files(base_rules(""), notes) == 0 && notes.find("Landlock") == std::string::npos)
        notes += "no Landlock; ";
      if (int error = install_policy(Policy::kLibrary, uint32_t(getpid())); error != 0)
        notes += std::string("no system-call policy (seccomp: ") + strerror(error) + "); ";
      ssize_t n = write(out[1], notes.data(), notes.size());
      (void)n;
      _exit(0);
    };
    if (!ns.pid) rest();
    pid_t init = fork();
    if (init == 0) rest();
    int status = 0;
    waitpid(init, &status, 0);
    _exit(0);
  }
  close(out[1]);
  std::string notes;
  char buffer[4096];
  for (ssize_t n; (n = read(out[0], buffer, sizeof buffer)) > 0;) notes.append(buffer, size_t(n));
  int status = 0;
  waitpid(child, &status, 0);
  while (!notes.empty() && (notes.back() == ' ' || notes.back() == ';')) notes.pop_back();
  std::printf("%s\n", notes.c_str());
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--check") == 0) return check_confinement();
  Arguments a;
  if (!parse(argc, argv, a)) {
    const char usage[] =
        "usage: autogdm-plugin-host [--run-dir DIR] [--read PATH]... LIB.so MEMORY_MB LOG_MB "
        "CPU_S, or autogdm-plugin-host [--run-dir DIR] [--read PATH]... --exec MEMORY_MB LOG_MB "
        "CPU_S COMMAND (run by autogdm bench)\n";
    ssize_t ignored = write(2, usage, sizeof usage - 1);
    (void)ignored;
    return 2;
  }
  // Nothing of bench's caller reaches the plug-in: only the descriptors of its channel.
  close_range(a.exec_mode ? 3 : 6, ~0U, 0);
  signal(SIGPIPE, SIG_IGN);
  signal(SIGXFSZ, SIG_IGN);  // a log at its size limit stops growing; the run goes on
  char** p = a.positional.data();
  const char* memory = p[a.exec_mode ? 0 : 1];
  // The run directory holds files and shared file mappings: a quarter of the memory limit.
  unsigned long long memory_mb = std::strtoull(memory, nullptr, 10);
  unsigned long long run_dir_mb = memory_mb > 0 ? std::max(16ULL, memory_mb / 4) : 1024;
  std::string notes;
  if (a.exec_mode) {
    confine_and_run(a.run_dir, run_dir_mb, notes, [&](const Namespaces& ns) {
      apply_limits(p[0], p[1], p[2]);
      if (!a.run_dir.empty()) {
        setenv("HOME", a.run_dir.c_str(), 1);
        setenv("TMPDIR", a.run_dir.c_str(), 1);
      }
      // The shell starts where bench was started, so that relative paths in the command work
      // (the files it may read there are those bench passed with --read).
      char cwd[4096] = "";
      if (!getcwd(cwd, sizeof cwd)) cwd[0] = '\0';
      std::string command = p[3];
      lock_down(a, ns, notes, Policy::kProgram, {});
      if (cwd[0] && chdir(cwd) != 0)
        dprintf(2, "autogdm-plugin-host: cannot enter %s: %s\n", cwd, strerror(errno));
      signal(SIGPIPE, SIG_DFL);  // a shell pipeline behaves as it would anywhere
      execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      dprintf(2, "autogdm-plugin-host: cannot run /bin/sh: %s\n", strerror(errno));
      _exit(127);
    });
  }
  confine_and_run(a.run_dir, run_dir_mb, notes, [&](const Namespaces& ns) {
    apply_limits(p[1], p[2], p[3]);
    Channel channel;
    channel.open_mailbox();
    std::string library = copy_library(p[0], a.run_dir);
    std::vector<PathRule> extra;
    if (a.run_dir.empty()) extra.push_back({library, kLlReadFile});
    lock_down(a, ns, notes, Policy::kLibrary, extra);
    _exit(host_library(library.c_str(), channel));
  });
}

namespace {

int host_library(const char* library, Channel& channel) {
  void* handle = dlopen(library, RTLD_NOW | RTLD_LOCAL);
  if (!handle) fail(std::string("cannot load the plug-in: ") + dlerror());
  using Entry = const autogdm_controller_api* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "autogdm_controller"));
  if (!entry)
    fail("exports no autogdm_controller() (see benchmark/include/autogdm/controller_abi.h)");
  const autogdm_controller_api* api = entry();
  if (!api) fail("autogdm_controller() returned NULL");
  if (api->abi_version != AUTOGDM_CONTROLLER_ABI_VERSION)
    fail("built for controller ABI version " + std::to_string(api->abi_version) +
         ", this autogdm speaks version " + std::to_string(AUTOGDM_CONTROLLER_ABI_VERSION));
  if (!api->create || !api->step || !api->destroy) fail("its table lacks create, step or destroy");
  if (!write_all(Writer('H')
                     .u32(api->abi_version)
                     .str(api->name ? api->name : "")
                     .str(api->parameters_json ? api->parameters_json : "")
                     .u8(api->parameters_json != nullptr)
                     .finish()))
    return 1;

  void* state = nullptr;
  std::string params;
  std::vector<autogdm_observation> obs;
  std::vector<std::vector<autogdm_neighbour>> neighbours;
  std::vector<autogdm_command> commands;
  std::string payload;
  Writer answer('C');
  for (;;) {
    char tag = 0;
    if (!channel.receive(tag, payload)) break;
    Reader r(payload);
    char error[512] = "";
    try {
      if (tag == 'B') {
        if (state) api->destroy(state);
        state = nullptr;
        autogdm_run_info info{};
        info.agents = r.i32();
        info.dt = r.f64();
        info.speed = r.f64();
        info.run_length = r.f64();
        info.laser_range = r.f64();
        info.seed = r.u64();
        info.has_wind = r.i32();
        params = r.str();
        info.params_json = params.c_str();
        obs.assign(size_t(std::max(0, info.agents)), autogdm_observation{});
        neighbours.assign(obs.size(), {});
        commands.assign(obs.size(), autogdm_command{});
        state = api->create(&info, error, sizeof error);
        error[sizeof error - 1] = '\0';  // a plug-in that forgot the NUL
        if (!state) fail(std::string("create() failed: ") + (error[0] ? error : "no message"));
        if (!channel.answer(Writer('O').finish())) break;
      } else if (tag == 'S') {
        uint32_t sequence = r.u32();
        int32_t n = r.i32();
        if (!state || n != int32_t(obs.size())) return 3;
        double t = 0;
        for (int32_t a = 0; a < n; ++a) {
          autogdm_observation& o = obs[size_t(a)];
          o.agent = r.i32();
          o.crashed = r.i32();
          o.t = r.f64();
          if (a == 0) t = o.t;
          o.x = r.f64();
          o.y = r.f64();
          o.vx = r.f64();
          o.vy = r.f64();
          for (double& l : o.laser) l = r.f64();
          o.gas = r.f64();
          o.has_wind = r.i32();
          o.wind[0] = r.f64();
          o.wind[1] = r.f64();
          int32_t m = r.i32();
          auto& list = neighbours[size_t(a)];
          list.resize(size_t(std::max(0, m)));
          for (autogdm_neighbour& x : list) {
            x.id = r.i32();
            x.x = r.f64();
            x.y = r.f64();
            x.gas = r.f64();
          }
          o.neighbour_count = int32_t(list.size());
          o.neighbours = list.data();
          commands[size_t(a)] = {0, 0};
        }
        int rc = api->step(state, obs.data(), n, commands.data(), error, sizeof error);
        error[sizeof error - 1] = '\0';
        if (rc != 0) {
          char t_text[32];
          snprintf(t_text, sizeof t_text, "%g", t);
          fail(std::string("step() at t = ") + t_text + " s returned " + std::to_string(rc) + ": " +
               (error[0] ? error : "no message"));
        }
        Writer& w = answer.restart('C');
        w.u32(sequence).i32(n);
        for (const autogdm_command& c : commands) w.f64(c.vx).f64(c.vy);
        if (!channel.answer(w.finish())) break;
      } else if (tag == 'X') {
        break;
      } else {
        return 3;
      }
    } catch (const std::exception&) {
      return 3;  // a malformed request: bench never sends one
    }
  }
  if (state) api->destroy(state);
  return 0;
}

}  // namespace
