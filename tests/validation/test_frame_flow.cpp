// Physics smoke tests of the frame and of the orifice plate at small size: spheres larger than
// the pore throats, or than the hole, are all retained; small enough spheres drain through.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/core/TimeStep.hpp"
#include "engine/frame/VoronoiFrame.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::frame;

namespace {

struct Drain {
  double passed_fraction;     ///< fell below z = 0
  double mean_speed_m_per_s;  ///< of the particles still above at the end
};

/// A 6 x 3 mm box, walls on the four sides, nothing below z = -3 mm, the given static surface
/// (a frame or an orifice plate) whose top is at z = top_m, and `count` spheres of dp inserted
/// at random between top_m + 0.2 mm and z = top_m + 10 mm, falling for `seconds`. Spheres are
/// removed (and counted) once they reach z = -2 mm.
Drain drain(std::shared_ptr<Frame> surface, double top_m, double dp_m, std::size_t count, double seconds) {
  SimulationConfig c;
  c.materials = {Material{}};
  c.box.lo_m = Vec3(0, 0, -3e-3);
  c.box.hi_m = Vec3(6e-3, 3e-3, top_m + 10e-3);
  c.box.boundary = {Boundary::Walls, Boundary::Walls, Boundary::Open};
  c.dt_s = defaultTimeStep(0.5 * dp_m, c.materials[0], 1.0);
  ThreadPool pool(1);
  Simulation sim(c, pool);
  sim.setFrame(std::move(surface), 0);
  InsertionSpec ins;
  ins.count = count;
  ins.radius_m = 0.5 * dp_m;
  ins.region_lo_m = Vec3(0, 0, top_m + 0.2e-3);
  ins.region_hi_m = c.box.hi_m;
  insertRandom(sim, ins);
  const auto steps = static_cast<std::uint64_t>(seconds / c.dt_s);
  std::size_t below = 0;
  for (std::uint64_t s = 0; s < steps; ++s) {
    sim.step();
    if (s % 2000 == 0) {
      std::vector<char> gone(sim.particles().size(), 0);
      for (std::size_t i = 0; i < gone.size(); ++i) gone[i] = sim.particles().z[i] < -2e-3;
      for (char g : gone) below += g;
      sim.removeParticles(gone);
    }
  }
  const auto& p = sim.particles();
  double speed = 0.0;
  std::size_t above = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.z[i] < 0.0) {
      ++below;
      continue;
    }
    ++above;
    speed += std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  }
  return {static_cast<double>(below) / static_cast<double>(count), above ? speed / static_cast<double>(above) : 0.0};
}

/// A 6 x 3 x 6 mm frame: 108 cells of 1 mm, D ~ 1.22 mm.
std::shared_ptr<Frame> smallFrame() {
  FrameSpec spec;
  spec.box_m = Vec3(6e-3, 3e-3, 6e-3);
  return std::make_shared<Frame>(buildVoronoiFrame(spec));
}

/// A plate at z = 0, 0.1 mm thick, with a hole of D_o at the middle of the box.
std::shared_ptr<Frame> orificePlate(double hole_m) {
  auto plate = std::make_shared<Frame>();
  plate->hi_m = Vec3(6e-3, 3e-3, 1e-3);
  plate->plates = {{Vec3(3e-3, 1.5e-3, 0.0), hole_m, 0.1e-3}};
  return plate;
}

}  // namespace

// dp = 1.1 mm, D/dp = 1.1: larger than any throat between cells (the windows are smaller than
// the pores). None gets through; the bed comes to rest on the frame. 0.15 s is ample: free fall
// over the 10 mm to the frame takes 45 ms.
TEST(FrameFlow, SpheresLargerThanThePoreThroatsAreRetained) {
  const Drain d = drain(smallFrame(), 6e-3, 1.1e-3, 40, 0.15);
  EXPECT_EQ(d.passed_fraction, 0.0);
  EXPECT_LT(d.mean_speed_m_per_s, 0.05);  // at rest (falling speed would be ~0.4 m/s)
}

// dp = 0.15 mm, D/dp ~ 8: the paper's continuous regime. 200 spheres drain through the 6 mm
// frame within 0.2 s (free fall through the box alone takes 60 ms), all but the few that come to
// rest on a ledge: the top of a strut, a joint, or the corner between a side wall and the face
// struts lying on it (with mu_s = mu_r = 0.3; the share measured: docs/engine.md, "Contact with
// the frame", Tests). At least 90% through.
TEST(FrameFlow, SpheresOfDOverDpEightDrainWithoutArrest) {
  const Drain d = drain(smallFrame(), 6e-3, 0.15e-3, 200, 0.2);
  EXPECT_GE(d.passed_fraction, 0.90) << "mean speed of those left " << d.mean_speed_m_per_s;
}

// dp = 1 mm on a hole of 0.9 mm: none passes.
TEST(OrificeFlow, SpheresLargerThanTheHoleStay) {
  EXPECT_EQ(drain(orificePlate(0.9e-3), 0.0, 1.0e-3, 30, 0.12).passed_fraction, 0.0);
}

// dp = 0.3 mm on a hole of 2.4 mm (D_o = 8 dp): the bed drains until only the heaps outside
// the hole's reach are left on the flat plate. Over a third of 300 spheres must pass within
// 0.25 s (the share measured: docs/engine.md, "Contact with the frame", Tests). (Beverloo's rate
// is a later validation.)
TEST(OrificeFlow, ABedDrainsThroughALargeHole) {
  const double passed = drain(orificePlate(2.4e-3), 0.0, 0.3e-3, 300, 0.25).passed_fraction;
  RecordProperty("passed_fraction", std::to_string(passed));
  EXPECT_GT(passed, 1.0 / 3.0);
}
