// The benchmark's timing loop with a removal plane (the orifice case): spheres that fall below
// it are removed, and the particle-steps count the particles present at each step.
#include <gtest/gtest.h>

#include "engine/bench/BenchCases.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/core/ThreadPool.hpp"

using namespace poreflow::engine;

TEST(BenchCases, TimingWithARemovalPlaneRemovesWhatFallsBelowIt) {
  ThreadPool pool(1);
  SimulationConfig c = benchConfig();
  c.walls.clear();  // nothing below: everything falls
  c.box.lo_m.z() = -3e-3;
  Simulation sim(c, pool);
  InsertionSpec ins;
  ins.count = 200;
  ins.radius_m = 0.5 * kBenchDiameter_m;
  ins.region_lo_m = Vec3(0, 0, -1.9e-3);
  ins.region_hi_m = Vec3(6e-3, 3e-3, 2e-3);
  insertRandom(sim, ins);
  for (double& vz : sim.mutableParticles().vz) vz = -1.0;
  // 1 m/s for 400 steps of 2.32 us is 0.93 mm: the spheres that start below -1.07 mm go.
  std::size_t expected_left = 0;
  for (double z : sim.particles().z) expected_left += z - 0.93e-3 - 0.5 * 9.81 * 0.93e-3 * 0.93e-3 > -2e-3 + 1e-5;
  const BenchResult r = timeSteps(sim, "test", 400, -2e-3);
  EXPECT_LT(r.particles, 200u);
  EXPECT_NEAR(static_cast<double>(r.particles), static_cast<double>(expected_left), 3.0);
  for (double z : sim.particles().z) EXPECT_GE(z, -2e-3 - 0.3e-3);  // removed within 100 steps of crossing
  // Particle-steps: between 400 x the survivors and 400 x all of them.
  const double particle_steps = r.particle_steps_per_second * r.wall_s;
  EXPECT_GT(particle_steps, 400.0 * static_cast<double>(r.particles) - 1.0);
  EXPECT_LT(particle_steps, 400.0 * 200.0 + 1.0);
}
