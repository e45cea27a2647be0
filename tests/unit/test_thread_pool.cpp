// The thread pool (engine/ThreadPool.hpp): every index run exactly once, by the chunk it belongs
// to, over many rounds, including rounds far apart (workers asleep) and more threads than cores.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "engine/ThreadPool.hpp"

using poreflow::engine::ThreadPool;

namespace {

/// Runs `rounds` parallelFor over n indices; each index counts its visits and records its chunk.
void expectEveryIndexOnce(ThreadPool& pool, std::size_t n, int rounds, std::chrono::microseconds pause) {
  std::vector<int> visits(n, 0), chunk(n, -1);
  for (int r = 0; r < rounds; ++r) {
    pool.parallelFor(n, [&](std::size_t b, std::size_t e, int k) {
      for (std::size_t i = b; i < e; ++i) {
        ++visits[i];
        chunk[i] = k;
      }
    });
    if (pause.count() > 0) std::this_thread::sleep_for(pause);
  }
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(visits[i], rounds) << "index " << i;
    const int k = chunk[i];
    ASSERT_GE(i, ThreadPool::chunkBegin(n, pool.threads(), k));
    ASSERT_LT(i, ThreadPool::chunkBegin(n, pool.threads(), k + 1));
  }
}

}  // namespace

TEST(ThreadPool, EveryIndexOnceInItsChunk) {
  ThreadPool one(1), two(2);
  expectEveryIndexOnce(one, 1000, 10, {});
  expectEveryIndexOnce(two, 1000, 2000, {});
  // Rounds further apart than the workers' spin: they sleep and are woken each time.
  expectEveryIndexOnce(two, 1000, 20, std::chrono::microseconds(2000));
  // Fewer indices than threads: empty chunks are fine.
  expectEveryIndexOnce(two, 1, 50, {});
}

TEST(ThreadPool, MoreThreadsThanCores) {
  const int threads = 4 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ThreadPool pool(threads);
  expectEveryIndexOnce(pool, 10000, 500, {});
}
