// A small persistent pool of std::thread workers for the nested sampler's
// proposal batches. The calling thread takes part as worker 0, so a pool of
// `num_threads` starts num_threads - 1 background threads (none for 1).
//
// Which worker runs which task is not deterministic; callers that need
// deterministic results must make each task's output depend only on the task
// index (the nested sampler gives every proposal its own random stream and
// per-worker scratch of identical alignment).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace nsfg::internal {

class WorkerPool {
 public:
  explicit WorkerPool(int num_threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int num_threads() const { return static_cast<int>(threads_.size()) + 1; }

  // Runs fn(task, worker) for every task in [0, num_tasks) and returns when
  // all are done; worker is in [0, num_threads()). Not reentrant. If a task
  // throws, the remaining tasks still run and the exception of the lowest
  // throwing task index is rethrown here.
  void ParallelFor(int num_tasks, const std::function<void(int, int)>& fn);

 private:
  void WorkerLoop(int worker);
  void RunTasks(int worker);

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable work_cv_;
  std::condition_variable done_cv_;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<bool> stop_{false};
  std::atomic<int> next_task_{0};
  std::atomic<int> pending_workers_{0};
  const std::function<void(int, int)>* fn_ = nullptr;
  int num_tasks_ = 0;
  std::mutex error_mutex_;
  int error_task_ = -1;
  std::exception_ptr error_;
};

}  // namespace nsfg::internal
