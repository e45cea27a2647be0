#pragma once
/// @file ThreadPool.hpp
/// A fixed set of worker threads running static, contiguous chunks of an index range. Chunks
/// depend only on the range and the thread count, and each task writes disjoint memory, so the
/// engine's results do not depend on scheduling.
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace poreflow::engine {

class ThreadPool {
 public:
  /// @param threads number of threads taking part, the caller included (>= 1)
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return m_threads; }

  /// Runs body(begin, end, chunk) over [0, n) in threads() contiguous chunks, chunk k on thread
  /// k (the caller runs chunk 0), and returns when all are done. Not reentrant.
  void parallelFor(std::size_t n, const std::function<void(std::size_t, std::size_t, int)>& body);

  /// Start of chunk k of [0, n) split into `chunks` parts.
  static std::size_t chunkBegin(std::size_t n, int chunks, int k) {
    return n * static_cast<std::size_t>(k) / static_cast<std::size_t>(chunks);
  }

 private:
  void workerLoop(int k);

  int m_threads;
  std::vector<std::thread> m_workers;
  std::mutex m_mutex;
  std::condition_variable m_start, m_done;
  const std::function<void(std::size_t, std::size_t, int)>* m_body = nullptr;
  std::size_t m_n = 0;
  std::size_t m_generation = 0;
  int m_pending = 0;
  bool m_stop = false;
};

}  // namespace poreflow::engine
