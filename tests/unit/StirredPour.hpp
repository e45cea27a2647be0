#pragma once
// A stirred pour shared by the tests that compare whole runs bit for bit (thread counts,
// instruction-set paths): 400 paper spheres inserted at random in a 3 x 3 x 6 mm box (walls in x
// and z, periodic in y), stirred so that most of them collide, run for 2,000 steps.
#include <cmath>
#include <vector>

#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"

namespace poreflow::testing {

using namespace poreflow::engine;

/// x, y, z, vx, wx, fz and tz of every particle after the run, at `threads` threads.
inline std::vector<double> stirredPourState(int threads, double mu_r, const contact::ModelSwitches& model = {}) {
  ThreadPool pool(threads);
  SimulationConfig config;
  config.materials = {Material{}};
  config.materials[0].rolling_friction = mu_r;
  config.box.hi_m = Vec3(3e-3, 3e-3, 6e-3);
  config.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Walls};
  config.dt_s = 2.32e-6;
  config.model = model;
  Simulation sim(config, pool);
  InsertionSpec spec;
  spec.count = 400;
  spec.radius_m = 1.5e-4;
  spec.region_hi_m = Vec3(3e-3, 3e-3, 3e-3);
  insertRandom(sim, spec);
  // A fixed pattern, not the Rng.
  auto& stirred = sim.mutableParticles();
  for (std::size_t i = 0; i < stirred.size(); ++i) {
    const double s = static_cast<double>(i);
    stirred.vx[i] = 0.4 * std::sin(1.7 * s);
    stirred.vy[i] = 0.4 * std::cos(2.3 * s);
    stirred.vz[i] = -0.4 * std::abs(std::sin(0.7 * s));
    stirred.wx[i] = 300.0 * std::sin(1.1 * s);
  }
  sim.run(2000);
  const auto& p = sim.particles();
  std::vector<double> state;
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.wx, &p.fz, &p.tz}) state.insert(state.end(), a->begin(), a->end());
  return state;
}

}  // namespace poreflow::testing
