#include "engine/ThreadPool.hpp"

#include <stdexcept>

namespace poreflow::engine {

ThreadPool::ThreadPool(int threads) : m_threads(threads) {
  if (threads < 1) throw std::invalid_argument("ThreadPool: threads must be >= 1");
  for (int k = 1; k < threads; ++k) m_workers.emplace_back([this, k] { workerLoop(k); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(m_mutex);
    m_stop = true;
  }
  m_start.notify_all();
  for (auto& t : m_workers) t.join();
}

void ThreadPool::parallelFor(std::size_t n,
                             const std::function<void(std::size_t, std::size_t, int)>& body) {
  if (m_threads == 1) {
    body(0, n, 0);
    return;
  }
  {
    std::lock_guard lock(m_mutex);
    m_body = &body;
    m_n = n;
    m_pending = m_threads - 1;
    ++m_generation;
  }
  m_start.notify_all();
  body(chunkBegin(n, m_threads, 0), chunkBegin(n, m_threads, 1), 0);
  std::unique_lock lock(m_mutex);
  m_done.wait(lock, [this] { return m_pending == 0; });
  m_body = nullptr;
}

void ThreadPool::workerLoop(int k) {
  std::size_t seen = 0;
  for (;;) {
    const std::function<void(std::size_t, std::size_t, int)>* body;
    std::size_t n;
    {
      std::unique_lock lock(m_mutex);
      m_start.wait(lock, [&] { return m_stop || m_generation != seen; });
      if (m_stop) return;
      seen = m_generation;
      body = m_body;
      n = m_n;
    }
    (*body)(chunkBegin(n, m_threads, k), chunkBegin(n, m_threads, k + 1), k);
    {
      std::lock_guard lock(m_mutex);
      if (--m_pending == 0) m_done.notify_one();
    }
  }
}

}  // namespace poreflow::engine
