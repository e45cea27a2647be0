#include "engine/stats/RadixSort.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <utility>

namespace poreflow::engine::experiment {

void sortPositive(std::vector<double>& v) {
  const std::size_t n = v.size();
  if (n < 512 || n > UINT32_MAX) {  // the histograms' set-up outweighs the passes; or their counts would wrap
    std::sort(v.begin(), v.end());
    return;
  }
  constexpr int kBits = 11, kPasses = 6;  // 6 x 11 >= 64 bits
  constexpr std::size_t kDigits = std::size_t{1} << kBits;
  std::vector<std::uint64_t> a(n), b(n);
  std::array<std::array<std::uint32_t, kDigits>, kPasses> count{};
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = std::bit_cast<std::uint64_t>(v[i]);
    for (int p = 0; p < kPasses; ++p) ++count[p][(a[i] >> (p * kBits)) & (kDigits - 1)];
  }
  for (int p = 0; p < kPasses; ++p) {
    auto& c = count[p];
    if (c[(a[0] >> (p * kBits)) & (kDigits - 1)] == n) continue;  // one digit for all: nothing moves
    std::uint32_t sum = 0;
    for (auto& k : c) sum += std::exchange(k, sum);
    for (std::size_t i = 0; i < n; ++i) b[c[(a[i] >> (p * kBits)) & (kDigits - 1)]++] = a[i];
    a.swap(b);
  }
  for (std::size_t i = 0; i < n; ++i) v[i] = std::bit_cast<double>(a[i]);
}

}  // namespace poreflow::engine::experiment
