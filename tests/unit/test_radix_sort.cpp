// The radix sort of positive doubles (engine/stats/RadixSort.hpp) against std::sort, bit for bit:
// values over many binades, ties, subnormals, +inf, and sizes on both sides of the switch to
// std::sort.
#include "engine/stats/RadixSort.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "engine/core/Rng.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;

TEST(RadixSort, SortsPositiveDoublesAsStdSortDoes) {
  Rng rng(5);
  for (std::size_t n : {0, 1, 2, 511, 512, 513, 4096, 100000}) {
    std::vector<double> v(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double u = rng.uniform();
      v[k] = u < 0.1    ? std::ldexp(1.0 + rng.uniform(), -1070)  // subnormal or near it
             : u < 0.3  ? 0.25 * static_cast<double>(1 + k % 7)   // ties
             : u < 0.31 ? std::numeric_limits<double>::infinity()
                        : std::exp(80.0 * (rng.uniform() - 0.5));  // 1e-17 .. 1e17
    }
    std::vector<double> want = v;
    std::sort(want.begin(), want.end());
    sortPositive(v);
    ASSERT_EQ(v.size(), want.size());
    for (std::size_t k = 0; k < n; ++k)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(v[k]), std::bit_cast<std::uint64_t>(want[k])) << "n " << n << ", k " << k;
  }
}

// Values that share their high bits (one binade) skip those passes: the low digits still sort.
TEST(RadixSort, SortsValuesOfOneBinade) {
  Rng rng(6);
  std::vector<double> v(3000);
  for (double& x : v) x = 1.0 + rng.uniform();
  std::vector<double> want = v;
  std::sort(want.begin(), want.end());
  sortPositive(v);
  EXPECT_EQ(v, want);
}
