#include "engine/core/ThreadPool.hpp"

#include <sched.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace poreflow::engine {

namespace {

/// How long an idle worker spins before it sleeps: longer than the gaps between the phases of
/// a step, short enough not to hold a core for long once the work stops.
constexpr std::chrono::microseconds kSpin{200};

inline void cpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

}  // namespace

int usableCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return std::max(1, CPU_COUNT(&set));
}

ThreadPool::ThreadPool(int threads)
    : m_threads(threads),
      // More threads than CPUs: a spinning thread holds the core the one it waits for needs.
      m_spin(threads <= usableCpus() ? kSpin : std::chrono::microseconds(0)) {
  if (threads < 1) throw std::invalid_argument("ThreadPool: threads must be >= 1");
  for (int k = 1; k < threads; ++k) m_workers.emplace_back([this, k] { workerLoop(k); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(m_mutex);
    m_stop.store(true);
    m_generation.fetch_add(1);
  }
  m_start.notify_all();
  for (auto& t : m_workers) t.join();
}

void ThreadPool::parallelFor(std::size_t n, const std::function<void(std::size_t, std::size_t, int)>& body) {
  if (m_threads == 1) {
    body(0, n, 0);
    return;
  }
  {
    std::lock_guard lock(m_mutex);
    m_body = &body;
    m_n = n;
    m_pending.store(m_threads - 1, std::memory_order_relaxed);
    m_generation.fetch_add(1, std::memory_order_release);
  }
  m_start.notify_all();
  body(chunkBegin(n, m_threads, 0), chunkBegin(n, m_threads, 1), 0);
  // The other chunks are running or about to: spin while they are short, then sleep, so that a
  // worker sharing this core is not starved by the wait for it.
  const auto spin_until = std::chrono::steady_clock::now() + m_spin;
  std::uint32_t spins = 0;
  for (int left; (left = m_pending.load(std::memory_order_acquire)) != 0;) {
    if (m_spin.count() > 0 && ((++spins & 63u) != 0 || std::chrono::steady_clock::now() < spin_until)) {
      cpuRelax();
      continue;
    }
    m_pending.wait(left, std::memory_order_acquire);
  }
}

void ThreadPool::workerLoop(int k) {
  std::uint64_t seen = 0;
  for (;;) {
    // Spin a while for the next body, then sleep until one comes.
    const auto spin_until = std::chrono::steady_clock::now() + m_spin;
    std::uint32_t spins = 0;
    while (m_generation.load(std::memory_order_acquire) == seen) {
      cpuRelax();
      if (m_spin.count() == 0 || ((++spins & 63u) == 0 && std::chrono::steady_clock::now() > spin_until)) {
        std::unique_lock lock(m_mutex);
        m_start.wait(lock, [&] { return m_generation.load() != seen; });
        break;
      }
    }
    if (m_stop.load()) return;
    const std::function<void(std::size_t, std::size_t, int)>* body;
    std::size_t n;
    {
      // parallelFor wrote these under the mutex before bumping the generation.
      std::lock_guard lock(m_mutex);
      seen = m_generation.load();
      body = m_body;
      n = m_n;
    }
    (*body)(chunkBegin(n, m_threads, k), chunkBegin(n, m_threads, k + 1), k);
    if (m_pending.fetch_sub(1, std::memory_order_acq_rel) == 1) m_pending.notify_one();
  }
}

}  // namespace poreflow::engine
