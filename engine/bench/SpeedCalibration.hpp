#pragma once
/// @file SpeedCalibration.hpp
/// A first measure of the engine's speed on this machine, for pricing work before any job has
/// run: 8,000 spheres of the bench's material (dp 0.3 mm, BenchCases.hpp) on a simple cubic
/// lattice, each touching its six neighbours as a settled bed's spheres touch about six, stepped
/// for a fraction of a second after the first neighbour build. docs/service.md says how the
/// daemon uses it and how far it is from a job's own speed.
#include <cstddef>
#include <cstdint>

namespace poreflow::engine {

struct SpeedCalibration {
  std::size_t particles = 0;
  std::uint64_t steps = 0;
  int threads = 1;
  double wall_s = 0.0;
  double particle_steps_per_s = 0.0;
};

/// Steps the lattice on `threads` threads until `wall_budget_s` has passed (at least 20 steps).
SpeedCalibration calibrateSpeed(int threads, double wall_budget_s);

}  // namespace poreflow::engine
