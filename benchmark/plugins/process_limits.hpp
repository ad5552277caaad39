#pragma once

#include <csignal>
#include <mutex>

namespace autogdm {

// Limits of a plug-in's process (the lib: host, an exec: command): the memory it allocates and the
// size of its stdout/stderr log. Options --plugin-memory and --plugin-log-limit.
struct ProcessLimits {
  double memory_mb = 4096;  // RLIMIT_DATA (heap and private mappings); 0: none
  double log_mb = 64;       // RLIMIT_FSIZE; writes past it are dropped; 0: none
};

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

}  // namespace autogdm
