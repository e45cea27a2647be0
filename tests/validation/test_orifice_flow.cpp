// The single-orifice plate at small size: spheres larger than the hole stay on the plate; a bed
// of spheres eight times smaller than the hole drains through it.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "engine/Insertion.hpp"
#include "engine/Simulation.hpp"
#include "engine/ThreadPool.hpp"
#include "engine/TimeStep.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::frame;

namespace {

/// A 6 x 3 mm box, walls on four sides, a plate at z = 0 (0.1 mm thick) with a hole of D_o at
/// its centre, spheres of dp inserted above. Returns the fraction that fell through.
double drainThroughOrifice(double dp_m, double hole_m, std::size_t count, double seconds) {
  auto plate = std::make_shared<Frame>();
  plate->hi_m = Vec3(6e-3, 3e-3, 1e-3);
  plate->plates = {{Vec3(3e-3, 1.5e-3, 0.0), hole_m, 0.1e-3}};
  SimulationConfig c;
  c.materials = {Material{}};
  c.box.lo_m = Vec3(0, 0, -3e-3);
  c.box.hi_m = Vec3(6e-3, 3e-3, 12e-3);
  c.box.boundary = {Boundary::Walls, Boundary::Walls, Boundary::Open};
  c.dt_s = defaultTimeStep(0.5 * dp_m, c.materials[0], 1.0);
  ThreadPool pool(1);
  Simulation sim(c, pool);
  sim.setFrame(plate, 0);
  InsertionSpec ins;
  ins.count = count;
  ins.radius_m = 0.5 * dp_m;
  ins.region_lo_m = Vec3(0, 0, 0.2e-3);
  ins.region_hi_m = Vec3(6e-3, 3e-3, 12e-3);
  insertRandom(sim, ins);
  sim.run(static_cast<std::uint64_t>(seconds / c.dt_s));
  std::size_t below = 0;
  for (double z : sim.particles().z) below += z < -0.1e-3;
  return static_cast<double>(below) / static_cast<double>(count);
}

}  // namespace

// dp = 1 mm on a hole of 0.9 mm: none passes.
TEST(OrificeFlow, SpheresLargerThanTheHoleStay) {
  EXPECT_EQ(drainThroughOrifice(1.0e-3, 0.9e-3, 30, 0.12), 0.0);
}

// dp = 0.3 mm on a hole of 2.4 mm (D_o = 8 dp): the bed drains until only the heaps outside
// the hole's reach are left on the flat plate. 48% of 300 spheres pass within 0.25 s; over a
// third is asked. (Beverloo's rate is a later validation.)
TEST(OrificeFlow, ABedDrainsThroughALargeHole) {
  const double passed = drainThroughOrifice(0.3e-3, 2.4e-3, 300, 0.25);
  RecordProperty("passed_fraction", std::to_string(passed));
  EXPECT_GT(passed, 1.0 / 3.0);
}
