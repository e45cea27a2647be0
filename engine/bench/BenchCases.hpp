#pragma once
/// @file BenchCases.hpp
/// The benchmark cases of `poreflow bench` (docs/benchmarks.md defines them exactly):
///  - "bed":  20,000 spheres, dp = 0.3 mm, paper material (E 1e7 Pa, nu 0.3, rho 2000, e 0.6,
///            mu_s 0.3, mu_r 0.3), box 6 x 3 mm (walls in x, periodic in y, floor at z = 0),
///            poured and settled, then timed at dt = 2.32e-6 s;
///  - "pour": the same spheres inserted at random, loosely, up to z = 61 mm, falling onto the
///            floor, timed from the insertion;
///  - "orifice": the settled bed on a plate with a hole of D_o = 8 dp at the middle of the
///            floor, draining through it; spheres below z = -2 mm are removed.
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "engine/core/Simulation.hpp"

namespace poreflow::engine {

inline constexpr std::size_t kBenchParticles = 20000;
inline constexpr double kBenchDiameter_m = 0.3e-3;
inline constexpr double kBenchDt_s = 2.32e-6;  ///< 0.2 of the Rayleigh time of these spheres
inline constexpr double kBenchPourTop_m = 61e-3;

/// Box, walls, material and dt shared by the cases.
SimulationConfig benchConfig();

/// The pour's starting state: kBenchParticles spheres inserted at random (seed 1), at rest.
std::unique_ptr<Simulation> makePourStart(ThreadPool& pool);

/// The settled bed, from `cache_dir`/bed-v<version>.ckpt when present, else poured, settled and
/// saved there. `log` receives progress lines while settling.
std::unique_ptr<Simulation> makeBedStart(ThreadPool& pool, const std::string& cache_dir,
                                         const std::function<void(const std::string&)>& log);

/// The orifice case's box without spheres: the bench's box lowered to z = -3 mm, no floor, a
/// 0.1 mm plate at z = 0 with a hole of `hole_diameter_m` at its middle.
std::unique_ptr<Simulation> makeOrificeBox(ThreadPool& pool, double hole_diameter_m);

/// The orifice case's start: the settled bed's spheres (positions, velocities, spins; contact
/// history starts afresh) on a 0.1 mm plate at z = 0 with a hole of 8 dp, nothing below.
std::unique_ptr<Simulation> makeOrificeStart(ThreadPool& pool, const std::string& cache_dir,
                                             const std::function<void(const std::string&)>& log);

struct BenchResult {
  std::string case_name;
  std::size_t particles;
  std::uint64_t steps;
  int threads;
  double dt_s;
  double wall_s;
  double particle_steps_per_second;
  PhaseTimes phases;
  std::uint64_t rebuilds;
  std::size_t pairs;           ///< listed pairs at the end
  std::size_t crossing_pairs;  ///< of which between two threads' chunks
};

/// Steps `sim` for `steps` and measures it (the state is advanced). With a removal plane, the
/// spheres below it are removed every 100 steps (the removal is timed too) and the particle-steps
/// are counted with the particles present at each step.
BenchResult timeSteps(Simulation& sim, const std::string& case_name, std::uint64_t steps,
                      std::optional<double> remove_below_m = std::nullopt);

/// Default cache directory: $POREFLOW_CACHE, else $XDG_CACHE_HOME/poreflow, else ~/.cache/poreflow.
std::string defaultCacheDir();

}  // namespace poreflow::engine
