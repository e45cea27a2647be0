#pragma once
/// @file FrameBench.hpp
/// The "frame" case of `poreflow bench`: the paper's default frame (6 x 3 x 20 mm, 1 mm
/// spacing, seed 1, periodic in y like the box) filled with the bench's spheres (dp = 0.3 mm,
/// so D/dp ~ 4) as the experiment fills (fillFrameThenAbove: the pores by rounds, the rest
/// above), settled on the plate at z = 0, then released by removing the plate. The frame comes
/// from the frame builder (engine/frame, CGAL); the other cases are in BenchCases.hpp.
#include <functional>
#include <memory>
#include <string>

#include "engine/bench/BenchCases.hpp"

namespace poreflow::engine::frame {

struct FrameBedSpec {
  std::size_t particles = kBenchParticles;
};

/// The box of the frame case: the bench's (walls in x, periodic y, dt, material) but 90 mm tall.
SimulationConfig frameBenchConfig();

/// The settled, filled frame, on its plate (the floor wall at z = 0). Cached in `cache_dir` as
/// a checkpoint (which holds the frame) when `spec` is the default; else built each time.
std::unique_ptr<Simulation> makeFrameBedStart(ThreadPool& pool, const std::string& cache_dir,
                                              const std::function<void(const std::string&)>& log,
                                              const FrameBedSpec& spec = {});

/// The released state: the settled spheres (positions, velocities, spins; contact history
/// afresh) and the frame, without the plate, in a box reaching down to z = -3 mm; the bench
/// removes spheres below z = -2 mm.
std::unique_ptr<Simulation> makeFrameStart(ThreadPool& pool, const std::string& cache_dir,
                                           const std::function<void(const std::string&)>& log,
                                           const FrameBedSpec& spec = {});

}  // namespace poreflow::engine::frame
