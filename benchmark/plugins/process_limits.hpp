#pragma once

#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace autogdm {

// Limits of a plug-in's process (the lib: host, an exec: command): the memory it allocates, the
// size of its stdout/stderr log (options --plugin-memory and --plugin-log-limit) and the CPU
// seconds it may use (each process; set from --run-timeout and --start-timeout).
struct ProcessLimits {
  double memory_mb = 4096;  // RLIMIT_DATA (heap and private mappings); 0: none
  double log_mb = 64;       // RLIMIT_FSIZE; writes past it are dropped; 0: none
  double cpu_s = 0;         // RLIMIT_CPU; 0: none
  std::string read_paths;   // --plugin-read: more files and folders it may read, ':'-separated
};

// A plug-in's private run directory (confinement.hpp): made empty for one process under the
// temporary folder, owned by nobody when bench runs as root (the plug-in runs as nobody then),
// removed with whatever is in it when this object goes. The host mounts a size-limited tmpfs over
// it in the plug-in's mount namespace, so usually nothing of the run reaches the disk at all.
class RunDirectory {
 public:
  RunDirectory() {
    std::error_code ec;
    std::filesystem::path base = std::filesystem::temp_directory_path(ec);
    if (ec) base = "/tmp";
    std::string pattern = (base / "autogdm-plugin-XXXXXX").string();
    if (!mkdtemp(pattern.data()))
      throw std::runtime_error("cannot make a run directory under " + base.string() + ": " +
                               std::strerror(errno));
    path_ = pattern;
    if (geteuid() == 0 && chown(path_.c_str(), 65534, 65534) != 0) {
    }
  }
  ~RunDirectory() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The confinement options of autogdm-plugin-host's command line: the run directory, then each
// path the plug-in may read (--plugin-read's, and `more`).
inline std::vector<std::string> confinement_arguments(const RunDirectory& run,
                                                      const ProcessLimits& limits,
                                                      const std::vector<std::string>& more = {}) {
  std::vector<std::string> args = {"--run-dir", run.path()};
  std::vector<std::string> reads = more;
  const std::string& text = limits.read_paths;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find(':', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) reads.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  for (const std::string& r : reads) {
    std::error_code ec;
    std::filesystem::path full = std::filesystem::absolute(r, ec);
    args.insert(args.end(), {"--read", ec ? r : full.string()});
  }
  return args;
}

// Once per process, before starting a plug-in: a write to a plug-in that died fails instead of
// ending bench (SIGPIPE), and SIGXFSZ is ignored, which children inherit, so a plug-in's log at
// its limit stops growing instead of killing the plug-in.
inline void ignore_plugin_signals() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::signal(SIGPIPE, SIG_IGN);
    std::signal(SIGXFSZ, SIG_IGN);
  });
}

// How a plug-in's process ended, read without reaping it: until it is reaped its pid stays taken,
// so its process group id cannot be reused by another process and the group can still be killed.
struct ProcessEnd {
  bool ended = false;
  bool signaled = false;
  int code = 0;  // exit status, or the signal
};

inline ProcessEnd process_end(pid_t pid) {
  siginfo_t info{};
  if (waitid(P_PID, id_t(pid), &info, WEXITED | WNOHANG | WNOWAIT) != 0) return {true, false, 0};
  if (info.si_pid != pid) return {};
  bool signaled = info.si_code == CLD_KILLED || info.si_code == CLD_DUMPED;
  return {true, signaled, info.si_status};
}

// Waits up to `seconds` for the process to end (not reaping it).
inline ProcessEnd wait_for_end(pid_t pid, double seconds) {
  auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    ProcessEnd end = process_end(pid);
    if (end.ended || std::chrono::steady_clock::now() >= until) return end;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// Ends a plug-in's process started as autogdm-plugin-host (a reaper leading its own process
// group): SIGTERM makes the reaper kill every descendant, those that left the group or the session
// included; if it has not ended within two seconds the group is killed. Then reaps it.
inline void end_plugin_process(pid_t pid) {
  if (pid <= 0) return;
  if (!process_end(pid).ended) {
    kill(pid, SIGTERM);
    wait_for_end(pid, 2.0);
  }
  kill(-pid, SIGKILL);  // before reaping: the group id is still the reaper's
  int status;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
}

inline std::string signal_text(int sig) {
  return std::to_string(sig) + " (" + strsignal(sig) + ")";
}

}  // namespace autogdm
