#include "autogdm/formats/temp_files.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <mutex>

namespace autogdm {
namespace {

// Fixed slots, so the handler touches no allocator: a path is copied in before its slot is
// marked used, and the handler only reads marked slots and calls unlink (async-signal-safe).
constexpr int kSlots = 64;
constexpr size_t kPathBytes = 4096;
struct Slot {
  std::atomic<bool> used{false};
  char path[kPathBytes];
};
Slot slots[kSlots];
std::mutex slots_mutex;  // registration and removal (never taken by the handler)

extern "C" void remove_temporaries_and_end(int sig) {
  for (Slot& s : slots)
    if (s.used.load(std::memory_order_acquire)) unlink(s.path);
  signal(sig, SIG_DFL);
  raise(sig);
}

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction current {};
      if (sigaction(sig, nullptr, &current) != 0 || current.sa_handler != SIG_DFL) continue;
      struct sigaction mine {};
      mine.sa_handler = remove_temporaries_and_end;
      sigemptyset(&mine.sa_mask);
      sigaction(sig, &mine, nullptr);
    }
  });
}

}  // namespace

void track_temporary(const std::filesystem::path& path) {
  const std::string& text = path.native();
  if (text.size() + 1 > kPathBytes) return;
  install_handlers();
  std::lock_guard lock(slots_mutex);
  for (Slot& s : slots) {
    if (s.used.load(std::memory_order_relaxed)) continue;
    std::memcpy(s.path, text.c_str(), text.size() + 1);
    s.used.store(true, std::memory_order_release);
    return;
  }
}

void untrack_temporary(const std::filesystem::path& path) {
  std::lock_guard lock(slots_mutex);
  for (Slot& s : slots) {
    if (s.used.load(std::memory_order_relaxed) && path.native() == s.path) {
      s.used.store(false, std::memory_order_release);
      return;
    }
  }
}

}  // namespace autogdm
