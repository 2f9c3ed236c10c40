// The evaluation's one way of spreading work over threads: items 0..count-1 run on `jobs`
// threads, each writing only its own result slot, so the results are the same, in the same
// order, whatever `jobs` is (`landsight eval --jobs`). Each item must use only its own objects
// (stages, renderers, texture libraries) and read shared inputs without changing them.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace landsight::eval {

// Runs item(i) for i in [0, count) on min(jobs, count) threads (the caller's among them).
// When items throw, the others still finish (no half-written slot is read) and the exception of
// the lowest failing index is rethrown: the same error as a run with one job would give first.
inline void parallel_for(int count, int jobs, const std::function<void(int)>& item) {
  std::atomic<int> next{0};
  std::vector<std::exception_ptr> failures(static_cast<std::size_t>(std::max(count, 0)));
  const auto work = [&] {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= count) return;
      try {
        item(i);
      } catch (...) {
        failures[static_cast<std::size_t>(i)] = std::current_exception();
      }
    }
  };
  const int threads = std::max(1, std::min(jobs, count));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : failures)
    if (e) std::rethrow_exception(e);
}

// Progress from several threads: one callback at a time, with a count that only goes up.
class ProgressCounter {
 public:
  ProgressCounter(const std::function<void(const std::string&, int, int)>& progress, int total)
      : progress_(progress), total_(total) {}
  void tick(const std::string& what) {
    const std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    if (progress_) progress_(what, done_, total_);
  }

 private:
  const std::function<void(const std::string&, int, int)>& progress_;
  std::mutex mutex_;
  int total_ = 0;
  int done_ = 0;
};

}  // namespace landsight::eval
