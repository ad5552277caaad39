#pragma once

#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

namespace autogdm {

inline int default_threads() { return std::max(1, int(std::thread::hardware_concurrency())); }

// Calls work(t) for t = 0 .. threads-1, each on its own thread (the caller's for t = 0), and
// rethrows the first exception. Deterministic results are the caller's business: give each
// thread a fixed share of the work.
template <class Work>
void run_threads(int threads, Work&& work) {
  threads = std::max(1, threads);
  std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) {
    pool.emplace_back([&, t] {
      try {
        work(t);
      } catch (...) {
        errors[size_t(t)] = std::current_exception();
      }
    });
  }
  try {
    work(0);
  } catch (...) {
    errors[0] = std::current_exception();
  }
  for (auto& thread : pool) thread.join();
  for (auto& error : errors) {
    if (error) std::rethrow_exception(error);
  }
}

}  // namespace autogdm
