// Physics smoke tests of the frame at small size: spheres larger than the frame's pore throats
// are all retained; spheres of D/dp ~ 8 drain through without arrest.
#include <gtest/gtest.h>

#include <memory>

#include "engine/Insertion.hpp"
#include "engine/Simulation.hpp"
#include "engine/ThreadPool.hpp"
#include "engine/TimeStep.hpp"
#include "engine/frame/FrameVolume.hpp"
#include "engine/frame/VoronoiFrame.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::frame;

namespace {

/// A 6 x 3 x 6 mm frame (108 cells of 1 mm, D ~ 1.22 mm) under a column of spheres of diameter
/// dp, walls on the four sides, nothing below. Returns the fraction that fell below the frame.
struct Drain {
  double passed_fraction;
  double mean_speed_m_per_s;  ///< of the particles still in the box at the end
};

Drain drain(double dp_m, std::size_t count, double seconds, int threads) {
  FrameSpec spec;
  spec.box_m = Vec3(6e-3, 3e-3, 6e-3);
  auto frame = std::make_shared<Frame>(buildVoronoiFrame(spec));
  SimulationConfig c;
  c.materials = {Material{}};
  c.box.lo_m = Vec3(0, 0, -3e-3);
  c.box.hi_m = Vec3(6e-3, 3e-3, 16e-3);
  c.box.boundary = {Boundary::Walls, Boundary::Walls, Boundary::Open};
  c.dt_s = defaultTimeStep(0.5 * dp_m, c.materials[0], 1.0);
  ThreadPool pool(threads);
  Simulation sim(c, pool);
  sim.setFrame(frame, 0);
  InsertionSpec ins;
  ins.count = count;
  ins.radius_m = 0.5 * dp_m;
  ins.region_lo_m = Vec3(0, 0, 6.2e-3);
  ins.region_hi_m = Vec3(6e-3, 3e-3, 16e-3);
  insertRandom(sim, ins);
  const auto steps = static_cast<std::uint64_t>(seconds / c.dt_s);
  std::size_t below = 0;
  for (std::uint64_t s = 0; s < steps; ++s) {
    sim.step();
    if (s % 2000 == 0) {
      // Remove what has left through the bottom: it fell through the whole frame.
      std::vector<char> gone(sim.particles().size(), 0);
      for (std::size_t i = 0; i < gone.size(); ++i) gone[i] = sim.particles().z[i] < -2e-3;
      for (char g : gone) below += g;
      sim.removeParticles(gone);
    }
  }
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) below += p.z[i] < 0.0;
  double speed = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) speed += std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  return {static_cast<double>(below) / static_cast<double>(count), p.size() ? speed / static_cast<double>(p.size()) : 0.0};
}

}  // namespace

// dp = 1.1 mm, D/dp = 1.1: larger than any throat between cells (the windows are smaller than
// the pores). None gets through; the bed comes to rest on the frame. 0.15 s is ample: free fall
// over the 10 mm to the frame takes 45 ms.
TEST(FrameFlow, SpheresLargerThanThePoreThroatsAreRetained) {
  const Drain d = drain(1.1e-3, 40, 0.15, 1);
  EXPECT_EQ(d.passed_fraction, 0.0);
  EXPECT_LT(d.mean_speed_m_per_s, 0.05);  // at rest (falling speed would be ~0.4 m/s)
}

// dp = 0.15 mm, D/dp ~ 8: the paper's continuous regime. 200 spheres drain through the 6 mm
// frame within 0.2 s (free fall through the box alone takes 60 ms), all but the few that come to
// rest on a ledge: the top of a strut, a joint, or the corner between a side wall and the face
// struts lying on it (~8% here, with mu_s = mu_r = 0.3). At least 90% through.
TEST(FrameFlow, SpheresOfDOverDpEightDrainWithoutArrest) {
  const Drain d = drain(0.15e-3, 200, 0.2, 1);
  EXPECT_GE(d.passed_fraction, 0.90) << "mean speed of those left " << d.mean_speed_m_per_s;
}
