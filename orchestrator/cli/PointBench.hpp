#pragma once
/// @file PointBench.hpp
/// `poreflow bench --case point`: one point of the study run as a study runs it (runJob, the
/// experiment's own fill and flow), timed as a study pays for it: core-seconds of the fill up to
/// the release, and core-seconds per simulated second of flow over a short window extended from
/// the released state. The default point is the paper's own scale at D/dp 5.6 (the 6 x 3 x 20
/// mm frame under a 20 mm bed, about 75,000 spheres); docs/benchmarks.md, "A point at the
/// paper's scale".
#include <string>

namespace poreflow::cli {

struct PointBenchOptions {
  std::string spec_path;   ///< a job spec; empty: {"D_over_dp": 5.6}
  double window_s = 0.01;  ///< simulated flow timed [s]
  int threads = 1;         ///< engine threads (core-seconds are wall x threads)
  std::string cache_dir;   ///< where the released state and its fill figures are kept
  bool refill = false;     ///< run the fill again even when it is cached
  bool json = false;       ///< one JSON object on stdout, else two lines of text
};

/// Runs the case; returns the exit status (0 done, 1 the run failed).
int pointBench(const PointBenchOptions& options);

}  // namespace poreflow::cli
