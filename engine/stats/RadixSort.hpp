#pragma once
/// @file RadixSort.hpp
/// Sorting of positive doubles by their bits: for finite x, y > 0 the IEEE 754 patterns, read
/// as unsigned integers, order as the values do, so a least-significant-digit radix sort gives
/// std::sort's result in O(N). The goodness-of-fit sets (10^5 synthetic clogs each, 200 sets)
/// and the gaps of a long run (10^6 and more) are sorted this way.
#include <vector>

namespace poreflow::engine::experiment {

/// Sorts v ascending. Every value must be > 0 (+inf sorts last; no NaN; unchecked: the callers'
/// values are positive by construction); below a few hundred values it is std::sort.
void sortPositive(std::vector<double>& v);

}  // namespace poreflow::engine::experiment
