#pragma once
/// @file PowerLawTail.hpp
/// The tail fit's scan (PowerLawFit, ClogStatistics.hpp) over clog durations held as distinct
/// values with counts: the form a bootstrap resample takes without sorting again, and the one
/// on which each x_min candidate costs O(1) for alpha and, nearly always, one event for its KS
/// distance (docs/experiment.md, "Clog statistics"; docs/benchmarks.md, "The clog statistics").
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/stats/ClogStatistics.hpp"

namespace poreflow::engine::experiment {

/// Clog durations, complete and censored, as ascending distinct values with their counts.
struct TailSample {
  std::vector<double> tau_s;    ///< distinct durations, ascending
  std::vector<double> log_tau;  ///< ln tau_s
  std::vector<std::uint32_t> complete, censored;

  /// From sorted complete durations u and sorted censored durations c (all > 0).
  static TailSample fromSorted(const std::vector<double>& u, const std::vector<double>& c);
  /// The sample with the given counts per distinct value (values counted 0 left out).
  TailSample withCounts(const std::vector<std::uint32_t>& complete_counts,
                        const std::vector<std::uint32_t>& censored_counts) const;
};

/// The fit of PowerLawFit on the sample: the x_min candidate of least KS distance among the
/// distinct complete durations with >= min_tail complete clogs at or above them.
std::optional<PowerLawFit> fitTail(const TailSample& sample, int min_tail);

}  // namespace poreflow::engine::experiment
