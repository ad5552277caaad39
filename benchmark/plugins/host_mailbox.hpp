#pragma once

// The shared-memory channel between autogdm bench and autogdm-plugin-host for the messages of a
// run (begin, steps, end): one request area and one answer area in a memfd mapped by both, each
// message framed as on the pipes (host_protocol.hpp), a sequence number per direction that the
// writer bumps after the message is in place, and a futex on it for a reader that has stopped
// spinning. A round trip is then two cache-line hand-overs instead of two pipe writes, two reads
// and two wake-ups (docs/controller-protocol.md has the figures).
//
// The pipes stay: the host's hello and its error messages travel on them, and a message too large
// for its area goes through the pipe with the area's length set to kViaPipe. The host can write
// anything into the mapping at any time; bench reads each answer once, bounded by the area's size,
// into memory of its own before it parses it, never waits on the futex without a time-out, and
// checks that the answer's sequence number is the one it asked for.
#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <ctime>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace autogdm::host {

inline constexpr uint32_t kViaPipe = 0xffffffffu;
inline constexpr size_t kMailboxArea = size_t(1) << 20;  // bytes per direction

struct MailboxHeader {
  alignas(64) std::atomic<uint32_t> request;  // the last request's number (bench writes)
  std::atomic<uint32_t> host_sleeping;        // the host waits on the futex (host writes)
  std::atomic<uint32_t> request_bytes;        // its framed length, or kViaPipe
  alignas(64) std::atomic<uint32_t> answer;   // the number of the request last answered (host)
  std::atomic<uint32_t> bench_sleeping;       // bench waits on the futex (bench writes)
  std::atomic<uint32_t> answer_bytes;         // (the lengths: relaxed; the numbers order them)
};
static_assert(std::atomic<uint32_t>::is_always_lock_free);

inline constexpr size_t kMailboxHeader = 256;
inline constexpr size_t kMailboxBytes = kMailboxHeader + 2 * kMailboxArea;
static_assert(sizeof(MailboxHeader) <= kMailboxHeader);

struct Mailbox {
  MailboxHeader* header = nullptr;
  char* request_area = nullptr;
  char* answer_area = nullptr;
  static Mailbox over(void* mapping) {
    char* base = static_cast<char*>(mapping);
    return {reinterpret_cast<MailboxHeader*>(base), base + kMailboxHeader,
            base + kMailboxHeader + kMailboxArea};
  }
};

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Wakes the processes waiting on `word` (a futex shared between processes: not _PRIVATE).
inline void futex_wake(std::atomic<uint32_t>& word) {
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(&word), FUTEX_WAKE, INT_MAX, nullptr, nullptr, 0);
}

// Sleeps while `word` holds `seen`, at most `timeout` (none when null), or until woken.
inline void futex_wait(std::atomic<uint32_t>& word, uint32_t seen, const timespec* timeout) {
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(&word), FUTEX_WAIT, seen, timeout, nullptr, 0);
}

// Spins until `word` differs from `seen` or `budget` has passed; true when it changed.
inline bool spin_until_changed(const std::atomic<uint32_t>& word, uint32_t seen,
                               std::chrono::nanoseconds budget) {
  if (budget.count() <= 0) return word.load(std::memory_order_acquire) != seen;
  auto until = std::chrono::steady_clock::now() + budget;
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (word.load(std::memory_order_acquire) != seen) return true;
      cpu_relax();
    }
    if (std::chrono::steady_clock::now() >= until) return false;
  }
}

// Publishes a new value of `word` and wakes the other side if it said it sleeps. With the
// sleeper's order (flag, then a second look at the word, then the futex, which looks again) one of
// the two always sees the other's store.
inline void post(std::atomic<uint32_t>& word, uint32_t value,
                 const std::atomic<uint32_t>& other_sleeping) {
  word.store(value, std::memory_order_seq_cst);
  if (other_sleeping.load(std::memory_order_seq_cst) != 0) futex_wake(word);
}

// The sleeping side of post(): waits (at most `timeout`, none when null) for `word` to leave
// `seen`. Returns whether it has.
inline bool sleep_while(std::atomic<uint32_t>& word, uint32_t seen,
                        std::atomic<uint32_t>& my_sleeping, const timespec* timeout) {
  my_sleeping.store(1, std::memory_order_seq_cst);
  if (word.load(std::memory_order_seq_cst) == seen) futex_wait(word, seen, timeout);
  my_sleeping.store(0, std::memory_order_relaxed);
  return word.load(std::memory_order_acquire) != seen;
}

// How long each side spins before it sleeps on the futex: bench waits for an answer that usually
// takes a few microseconds; the host waits for the next step, which bench simulates in a few
// microseconds more. None on a one-core machine, where spinning only delays the other side.
inline std::chrono::nanoseconds spin_budget(std::chrono::microseconds wanted) {
  static const bool several_cores = sysconf(_SC_NPROCESSORS_ONLN) > 1;
  return several_cores ? std::chrono::nanoseconds(wanted) : std::chrono::nanoseconds(0);
}

}  // namespace autogdm::host
