#pragma once

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace autogdm {

inline int default_threads() {
  return std::max(1, int(std::thread::hardware_concurrency()));
}

// A fixed set of worker threads that run one job at a time: run(work) calls work(t) for
// t = 0 .. size()-1 (t = 0 on the caller's thread), waits for all, and rethrows the first
// exception. Kept alive between jobs, so a job per simulation step costs no thread start.
// Deterministic results are the caller's business: give each t a fixed share of the work.
class ThreadPool {
 public:
  explicit ThreadPool(int threads) : size_(std::max(1, threads)), errors_(size_t(size_)) {
    for (int t = 1; t < size_; ++t) workers_.emplace_back([this, t] { loop(t); });
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  ~ThreadPool() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }

  int size() const { return size_; }

  void run(const std::function<void(int)>& work) {
    {
      std::lock_guard lock(mutex_);
      job_ = &work;
      pending_ = size_ - 1;
      ++generation_;
      std::fill(errors_.begin(), errors_.end(), nullptr);
    }
    wake_.notify_all();
    try {
      work(0);
    } catch (...) {
      errors_[0] = std::current_exception();
    }
    std::unique_lock lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
    for (auto& error : errors_) {
      if (error) std::rethrow_exception(error);
    }
  }

 private:
  void loop(int t) {
    uint64_t seen = 0;
    for (;;) {
      const std::function<void(int)>* job;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        job = job_;
      }
      try {
        (*job)(t);
      } catch (...) {
        errors_[size_t(t)] = std::current_exception();
      }
      {
        std::lock_guard lock(mutex_);
        --pending_;
      }
      done_.notify_one();
    }
  }

  int size_;
  std::vector<std::thread> workers_;
  std::vector<std::exception_ptr> errors_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* job_ = nullptr;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
};

}  // namespace autogdm
