#pragma once
/// @file SceneRunner.hpp
/// Runs a Scene for its steps, writing the trajectory of the chosen particles.
#include <functional>
#include <ostream>

#include "engine/io/Scene.hpp"

namespace poreflow::engine {

/// Progress of a run, reported about once per wall-clock second.
struct SceneProgress {
  std::uint64_t step, steps;
  double time_s;
  double wall_s;
  double eta_s;
};

/// Builds the simulation, runs it, writes rows (CSV with a header, or one JSON object per line)
/// at step 0, every output.every steps and at the last step: step, time_s, id, position,
/// velocity, omega, contact force (sum over contacts, gravity excluded), contacts and the
/// largest overlap. Returns the finished simulation's step count.
std::uint64_t runScene(const Scene& scene, std::ostream& trajectory,
                       const std::function<void(const SceneProgress&)>& progress = {});

}  // namespace poreflow::engine
