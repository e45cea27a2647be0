// The thread pool (engine/core/ThreadPool.hpp): every index run exactly once, by the chunk it belongs
// to, over many rounds, including rounds far apart (workers asleep) and more threads than cores.
#include <gtest/gtest.h>

#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "engine/core/ThreadPool.hpp"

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

namespace {
/// Wall seconds for `rounds` parallelFor of a step-sized body (~50 us of arithmetic).
double timeRounds(ThreadPool& pool, int rounds) {
  std::vector<double> out(4096, 0.0);
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < rounds; ++r)
    pool.parallelFor(out.size(), [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i)
        for (int k = 0; k < 20; ++k) out[i] = out[i] * 0.999 + static_cast<double>(k);
    });
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

// Two threads on one CPU: a caller spinning on the worker it waits for would hold the only core
// while the worker waits to run (an order of magnitude slower than one thread before the caller
// slept on the counter: docs/benchmarks.md). Pinned to one CPU, the 2-thread pool must stay
// within twice the 1-thread pool's time: the failure is far beyond that, the machine's noise
// well within it (docs/benchmarks.md).
TEST(ThreadPool, TwoThreadsOnOneCpuAreNotMuchSlowerThanOne) {
  cpu_set_t before;
  ASSERT_EQ(sched_getaffinity(0, sizeof before, &before), 0);
  cpu_set_t one;
  CPU_ZERO(&one);
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &before)) {
      CPU_SET(c, &one);
      break;
    }
  ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
  EXPECT_EQ(poreflow::engine::usableCpus(), 1);
  // The best of three interleaved runs each, so that another process on the CPU (ctest -j2)
  // during one run does not decide the ratio.
  double t1 = 1e9, t2 = 1e9;
  for (int repeat = 0; repeat < 3; ++repeat) {
    ThreadPool pool1(1);
    t1 = std::min(t1, timeRounds(pool1, 2000));
    ThreadPool pool2(2);  // its worker inherits the one-CPU mask
    t2 = std::min(t2, timeRounds(pool2, 2000));
  }
  sched_setaffinity(0, sizeof before, &before);
  std::printf("one CPU: 1 thread %.3f s, 2 threads %.3f s (ratio %.2f)\n", t1, t2, t2 / t1);
  EXPECT_LT(t2, 2.0 * t1 + 0.05);
  EXPECT_GE(poreflow::engine::usableCpus(), 1);
}
