// A minimal parallel loop for the harness (references, output writing):
// std::threads, no pool, exceptions carried back to the caller.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace nsfg {

// Runs fn(task) for task in [0, n) on `threads` std::threads (the caller's
// among them); rethrows the first exception (lowest task index).
inline void ParallelTasks(int n, int threads, const std::function<void(int)>& fn) {
  std::atomic<int> next{0};
  std::vector<std::exception_ptr> errors(std::max(n, 0));
  auto worker = [&]() {
    for (int t = next++; t < n; t = next++) {
      try {
        fn(t);
      } catch (...) {
        errors[t] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < std::min(threads, n); ++w) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace nsfg
