#include "engine/bench/SpeedCalibration.hpp"

#include <chrono>

#include "engine/bench/BenchCases.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"

namespace poreflow::engine {

SpeedCalibration calibrateSpeed(int threads, double wall_budget_s) {
  ThreadPool pool(threads);
  Simulation sim(benchConfig(), pool);
  // 20 x 10 spheres per layer fill the 6 x 3 mm box; 40 layers. A spacing of 0.999 dp makes
  // every neighbour a contact from the first step, as in a bed at rest.
  const double dp = kBenchDiameter_m, spacing = 0.999 * dp;
  for (int k = 0; k < 40; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 20; ++i)
        sim.addParticle(Vec3((i + 0.5) * dp, (j + 0.5) * dp, 0.5 * dp + k * spacing), Vec3::Zero(), Vec3::Zero(),
                        0.5 * dp, 0);
  sim.run(5);  // the first neighbour build and the first contacts, as the bench leaves out set-up
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  SpeedCalibration c;
  c.particles = sim.particles().size();
  c.threads = threads;
  do {
    sim.run(20);
    c.steps += 20;
    c.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  } while (c.wall_s < wall_budget_s);
  c.particle_steps_per_s = static_cast<double>(c.particles) * static_cast<double>(c.steps) / c.wall_s;
  return c;
}

}  // namespace poreflow::engine
