#pragma once
/// @file ThreadPool.hpp
/// A fixed set of worker threads running static, contiguous chunks of an index range. Chunks
/// depend only on the range and the thread count, and each task writes disjoint memory, so the
/// engine's results do not depend on scheduling.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace poreflow::engine {

/// The CPUs this process may run on (sched_getaffinity; a batch system's cgroup or taskset
/// narrows it), at least 1. A pool larger than this waits on its own descheduled threads.
int usableCpus();

class ThreadPool {
 public:
  /// @param threads number of threads taking part, the caller included (>= 1)
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return m_threads; }

  /// Runs body(begin, end, chunk) over [0, n) in threads() contiguous chunks, chunk k on thread
  /// k (the caller runs chunk 0), and returns when all are done. Not reentrant; body must not
  /// throw.
  void parallelFor(std::size_t n, const std::function<void(std::size_t, std::size_t, int)>& body);

  /// Start of chunk k of [0, n) split into `chunks` parts.
  static std::size_t chunkBegin(std::size_t n, int chunks, int k) {
    return n * static_cast<std::size_t>(k) / static_cast<std::size_t>(chunks);
  }

 private:
  void workerLoop(int k);

  int m_threads;
  std::chrono::microseconds m_spin;  ///< how long a wait spins before it sleeps; 0 when oversubscribed
  std::vector<std::thread> m_workers;
  // A step calls parallelFor several times, a few hundred microseconds apart: workers spin for
  // a while before they sleep, since waking a sleeping thread costs tens of microseconds.
  std::mutex m_mutex;
  std::condition_variable m_start;
  const std::function<void(std::size_t, std::size_t, int)>* m_body = nullptr;
  std::size_t m_n = 0;
  std::atomic<std::uint64_t> m_generation{0};  ///< bumped (under m_mutex) for each parallelFor
  /// Workers still running the current body; the caller spins on it briefly, then sleeps on it
  /// (atomic wait), so that on a shared core the workers it waits for can run.
  std::atomic<int> m_pending{0};
  std::atomic<bool> m_stop{false};
};

}  // namespace poreflow::engine
