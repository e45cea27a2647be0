// Simulation: validation of inputs, conservation, history across rebuilds and periodic wrap,
// blow-up detection, thread-count independence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "engine/core/Error.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/TimeStep.hpp"
#include "tests/unit/StirredPour.hpp"

using namespace poreflow::engine;

namespace {

constexpr double kRadius = 1.5e-4;  // dp = 0.3 mm, the paper's default
constexpr double kDt = 2.32e-6;

SimulationConfig paperBox(Vec3 hi = Vec3(3e-3, 3e-3, 6e-3)) {
  SimulationConfig c;
  c.materials = {Material{}};
  c.materials[0].name = "paper";
  c.box.hi_m = hi;
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Walls};
  c.dt_s = kDt;
  return c;
}

std::string expectInputError(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

}  // namespace

TEST(Simulation, RejectsBadParticlesAndSteps) {
  ThreadPool pool(1);
  Simulation sim(paperBox(), pool);
  EXPECT_NE(expectInputError([&] {
              sim.addParticle(Vec3(1e-3, 1e-3, 1e-3), Vec3::Zero(), Vec3::Zero(), -1e-4, 0);
            }).find("radius"),
            std::string::npos);
  EXPECT_NE(expectInputError([&] {
              sim.addParticle(Vec3(1e-3, std::nan(""), 1e-3), Vec3::Zero(), Vec3::Zero(), 1e-4, 0);
            }).find("finite"),
            std::string::npos);
  EXPECT_NE(expectInputError([&] {
              sim.addParticle(Vec3(1e-3, 1e-3, 1e-3), Vec3::Zero(), Vec3::Zero(), 1e-4, 3);
            }).find("material"),
            std::string::npos);
  SimulationConfig c = paperBox();
  c.dt_s = 1e-4;  // far above the Rayleigh time of a 0.3 mm sphere (1.16e-5 s)
  Simulation big(c, pool);
  EXPECT_NE(expectInputError([&] {
              big.addParticle(Vec3(1e-3, 1e-3, 1e-3), Vec3::Zero(), Vec3::Zero(), kRadius, 0);
            }).find("stability limit"),
            std::string::npos);
  c.dt_s = -1;
  EXPECT_NE(expectInputError([&] { Simulation s(c, pool); }).find("dt_s"), std::string::npos);
}

TEST(Simulation, RejectsMoreWallsThanTheContactMaskHolds) {
  ThreadPool pool(1);
  SimulationConfig c = paperBox();
  c.walls.resize(kMaxWalls - 6 + 1);
  EXPECT_NE(expectInputError([&] { Simulation s(c, pool); }).find("walls: at most 26"), std::string::npos);
  c.walls.resize(kMaxWalls - 6);
  EXPECT_NO_THROW(Simulation(c, pool));
}

TEST(Simulation, DefaultTimeStepOfThePaper) {
  Material m;
  // 0.2 T_R for dp = 0.3 mm is the 2.32e-6 s of the bench (issue text), to 0.5%.
  EXPECT_NEAR(kRayleighFraction * rayleighTime(kRadius, m), 2.32e-6, 0.005 * 2.32e-6);
  // At 1 m/s the 20-steps-per-contact rule is the stricter one.
  const double dt = defaultTimeStep(kRadius, m, 1.0);
  const PairProperties pp = mixMaterials(m, m);
  const double mass = 2000 * 4.0 / 3.0 * M_PI * std::pow(kRadius, 3);
  EXPECT_NEAR(dt, hertzContactDuration(pp.effective_modulus_Pa, 0.5 * kRadius, 0.5 * mass, 1.0) / 20, 1e-15);
  EXPECT_LT(dt, 2.32e-6);
}

TEST(Simulation, PairCollisionConservesMomentumAndSeparates) {
  ThreadPool pool(1);
  SimulationConfig c = paperBox();
  c.gravity_m_per_s2.setZero();
  c.dt_s = 1e-8;
  Simulation sim(c, pool);
  sim.addParticle(Vec3(1.0e-3, 1.5e-3, 3e-3), Vec3(0.1, 0.02, 0), Vec3::Zero(), kRadius, 0);
  sim.addParticle(Vec3(1.31e-3, 1.5e-3, 3e-3), Vec3(-0.1, 0, 0), Vec3(0, 0, 50), kRadius, 0);
  const auto& p = sim.particles();
  auto momentum = [&] {
    return Vec3(p.mass[0] * p.vx[0] + p.mass[1] * p.vx[1], p.mass[0] * p.vy[0] + p.mass[1] * p.vy[1],
                p.mass[0] * p.vz[0] + p.mass[1] * p.vz[1]);
  };
  const Vec3 before = momentum();
  bool touched = false;
  for (int s = 0; s < 20000; ++s) {
    sim.step();
    touched |= sim.contactSummary(0).contacts > 0;
  }
  EXPECT_TRUE(touched);
  EXPECT_EQ(sim.contactSummary(0).contacts, 0);  // apart again
  // Pairwise forces cancel exactly in the gather (F and -F of one pair): only rounding remains.
  EXPECT_NEAR((momentum() - before).norm(), 0.0, 1e-12 * before.norm());
}

namespace {
struct ShearRun {
  double max_history_m = 0.0;
  Vec3 final_velocity_upper = Vec3::Zero();
  std::uint64_t rebuilds = 0;
  bool wrapped = false;
  bool contact_seen = false;
};

// An upper sphere meets a lower one at 0.01 m/s (a contact of ~7e-5 s) while both travel along
// the periodic y axis at 0.5 m/s and the upper one shears along x at 1 mm/s. Friction is high so
// the tangential spring only grows.
ShearRun shearRun(double y0, double skin_m) {
  ThreadPool pool(1);
  SimulationConfig c = paperBox(Vec3(3e-3, 1.5e-3, 6e-3));
  c.box.boundary = {Boundary::Open, Boundary::Periodic, Boundary::Open};
  c.gravity_m_per_s2.setZero();
  c.dt_s = 1e-8;
  c.skin_m = skin_m;
  c.materials[0].sliding_friction = 10.0;
  c.materials[0].rolling_friction = 0.0;
  Simulation sim(c, pool);
  sim.addParticle(Vec3(1.5e-3, y0, 3e-3), Vec3(0, 0.5, 0), Vec3::Zero(), kRadius, 0);
  sim.addParticle(Vec3(1.5e-3, y0, 3e-3 + 2 * kRadius), Vec3(1e-3, 0.5, -0.01), Vec3::Zero(), kRadius, 0);
  ShearRun r;
  sim.prepare();
  const std::uint64_t rebuilds0 = sim.rebuildCount();
  for (int s = 0; s < 6000; ++s) {
    sim.step();
    for (const auto& v : sim.contacts().pairs()) r.max_history_m = std::max(r.max_history_m, v.norm());
    r.wrapped |= sim.particles().y[0] < y0 - 0.5e-3 || sim.particles().y[1] < y0 - 0.5e-3;
    r.contact_seen |= sim.contactSummary(0).contacts > 0;
  }
  r.final_velocity_upper = sim.particles().velocity(sim.indexOf(1).value());
  r.rebuilds = sim.rebuildCount() - rebuilds0;
  return r;
}
}  // namespace

TEST(Simulation, TangentialHistorySurvivesRebuildsAndPeriodicWrap) {
  const ShearRun wrapping = shearRun(1.49e-3, 1e-6);  // crosses y = L, rebuilds often
  const ShearRun reference = shearRun(0.5e-3, 1e-4);  // far from the face, never rebuilds
  ASSERT_TRUE(wrapping.contact_seen);
  EXPECT_TRUE(wrapping.wrapped);
  EXPECT_FALSE(reference.wrapped);
  EXPECT_GE(wrapping.rebuilds, 5u);
  EXPECT_EQ(reference.rebuilds, 0u);
  EXPECT_GT(reference.max_history_m, 1e-9);
  // Same physics up to rounding of positions shifted by 1 mm: a lost or reset history would
  // change the tangential force by 100% and the x velocity at the percent level.
  EXPECT_NEAR(wrapping.max_history_m, reference.max_history_m, 1e-9 * reference.max_history_m);
  EXPECT_NEAR(wrapping.final_velocity_upper.x(), reference.final_velocity_upper.x(), 1e-9);
  EXPECT_NEAR(wrapping.final_velocity_upper.z(), reference.final_velocity_upper.z(), 1e-9);
}

// Particles test only the walls within a skin of them at the list's build; a wall that moves is
// tested by all. Here nothing moves but the plate, so the list is never rebuilt, and the plate
// must still reach the particle it starts far (0.85 mm, ~30 skins) below.
TEST(Simulation, MovingWallReachesParticlesBeyondTheSkinWithoutARebuild) {
  ThreadPool pool(1);
  SimulationConfig config = paperBox();
  config.gravity_m_per_s2 = Vec3::Zero();
  Wall plate;
  plate.name = "plate";
  plate.point_m = Vec3(0.0, 0.0, 1e-3);
  plate.velocity_m_per_s = Vec3(0.0, 0.0, 0.5);
  config.walls = {plate};
  Simulation sim(config, pool);
  sim.addParticle(Vec3(1.5e-3, 1.5e-3, 2e-3), Vec3::Zero(), Vec3::Zero(), kRadius, 0);
  std::uint64_t steps = 0;
  while (sim.particles().vz[0] == 0.0 && steps < 1500) {
    sim.step();
    ++steps;
  }
  EXPECT_NEAR(static_cast<double>(steps), 0.85e-3 / 0.5 / kDt, 2.0);  // touched on time
  EXPECT_EQ(sim.rebuildCount(), 1u) << "the list of the start was still in use";
  sim.run(1000);
  EXPECT_GT(sim.particles().vz[0], 0.5);  // pushed ahead of the plate, then bounced off it
}

TEST(Simulation, BlowUpNamesParticleAndStep) {
  ThreadPool pool(1);
  SimulationConfig c = paperBox();
  c.gravity_m_per_s2.setZero();
  c.dt_s = 2e-6;  // fine for 0.3 mm spheres at moderate speed, not at 30 m/s
  Simulation sim(c, pool);
  sim.addParticle(Vec3(1.0e-3, 1.5e-3, 3e-3), Vec3(30, 0, 0), Vec3::Zero(), kRadius, 0);
  sim.addParticle(Vec3(1.32e-3, 1.5e-3, 3e-3), Vec3(-30, 0, 0), Vec3::Zero(), kRadius, 0);
  try {
    sim.run(100);
    FAIL() << "no blow-up detected";
  } catch (const BlowUpError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("particle id 0"), std::string::npos) << msg;
    EXPECT_NE(msg.find("step"), std::string::npos) << msg;
    EXPECT_NE(msg.find("time step"), std::string::npos) << msg;
  }
}

// A non-finite velocity or spin is caught in the step that makes it (the closing half kick's
// vectorised test, Integrator.cpp), naming the first such particle whatever the thread count.
TEST(Simulation, ANonFiniteSpinIsABlowUpNamingTheFirstParticle) {
  for (int threads : {1, 3}) {
    SCOPED_TRACE("threads = " + std::to_string(threads));
    ThreadPool pool(threads);
    Simulation sim(paperBox(), pool);
    for (int k = 0; k < 300; ++k)  // apart, touching nothing
      sim.addParticle(Vec3(0.4e-3 + 0.4e-3 * (k % 6), 0.4e-3 + 0.4e-3 * (k / 6 % 6), 0.4e-3 + 0.4e-3 * (k / 36)),
                      Vec3::Zero(), Vec3::Zero(), kRadius, 0);
    sim.run(3);
    auto& p = sim.mutableParticles();
    std::size_t first = p.size();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] == 250 || p.id[i] == 17) {
        p.wz[i] = i % 2 ? std::numeric_limits<double>::infinity() : std::numeric_limits<double>::quiet_NaN();
        first = std::min(first, i);
      }
    try {
      sim.run(1);
      FAIL() << "no blow-up detected";
    } catch (const BlowUpError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("blow-up at step 4"), std::string::npos) << msg;
      EXPECT_NE(msg.find("particle id " + std::to_string(p.id[first]) + " has a non-finite velocity"),
                std::string::npos)
          << msg;
    }
  }
}

TEST(Simulation, RemovingParticlesKeepsOthersHistory) {
  ThreadPool pool(1);
  SimulationConfig c = paperBox();
  Simulation sim(c, pool);
  InsertionSpec spec;
  spec.count = 300;
  spec.radius_m = kRadius;
  spec.region_hi_m = Vec3(3e-3, 3e-3, 6e-3);
  insertRandom(sim, spec);
  sim.run(15000);  // 35 ms: the spheres have landed and touch
  const auto before = sim.pairHistory();
  ASSERT_FALSE(before.empty());
  std::vector<char> remove(sim.particles().size(), 0);
  remove[0] = 1;
  const ParticleId gone = sim.particles().id[0];
  sim.removeParticles(remove);
  sim.prepare();
  const auto after = sim.pairHistory();
  std::size_t kept = 0;
  for (const auto& h : before)
    if ((h.key >> 32) != gone && (h.key & 0xffffffffu) != gone) ++kept;
  EXPECT_EQ(after.size(), kept);
  EXPECT_FALSE(sim.indexOf(gone).has_value());
}

// The fill by rounds asks its stop callback every 1000 steps and ends at the first true: here
// after the first round's insertion and 2000 of its 5000 settling steps, keeping what it placed.
TEST(Simulation, FillByRoundsStopsWhenAsked) {
  ThreadPool pool(1);
  Simulation sim(paperBox(), pool);
  InsertionSpec spec;
  spec.count = 200;
  spec.radius_m = kRadius;
  spec.region_hi_m = Vec3(3e-3, 3e-3, 6e-3);
  int asked = 0;
  const std::size_t placed = fillByRounds(sim, spec, 5000, 0.01, 40, nullptr, [&] { return ++asked > 3; });
  EXPECT_EQ(asked, 4);  // before round 1, then before each 1000 steps
  EXPECT_EQ(placed, sim.particles().size());
  EXPECT_GT(placed, 0u);
  EXPECT_NEAR(sim.time() / sim.dt(), 2000.0, 1e-6);
}

TEST(Simulation, ScalingRadiiGivesTheSpheresAddedAtTheNewRadius) {
  ThreadPool pool(1);
  Simulation grown(paperBox(), pool), added(paperBox(), pool);
  grown.addParticle(Vec3(1e-3, 1e-3, 1e-3), Vec3::Zero(), Vec3::Zero(), 0.8 * kRadius, 0);
  grown.scaleRadii(1.25);
  added.addParticle(Vec3(1e-3, 1e-3, 1e-3), Vec3::Zero(), Vec3::Zero(), 0.8 * kRadius * 1.25, 0);
  const auto &g = grown.particles(), &a = added.particles();
  EXPECT_EQ(g.radius[0], a.radius[0]);
  EXPECT_EQ(g.mass[0], a.mass[0]);
  EXPECT_EQ(g.inv_mass[0], a.inv_mass[0]);
  EXPECT_EQ(g.inv_inertia[0], a.inv_inertia[0]);
  EXPECT_NE(expectInputError([&] { grown.scaleRadii(0.0); }).find("positive"), std::string::npos);
  EXPECT_NE(expectInputError([&] { grown.scaleRadii(std::nan("")); }).find("positive"), std::string::npos);
  // dt is 0.2 T_R of kRadius: a sphere shrunk to a tenth would be unstable.
  EXPECT_NE(expectInputError([&] { grown.scaleRadii(0.1); }).find("stability limit"), std::string::npos);
  EXPECT_EQ(g.radius[0], a.radius[0]);  // a refused scaling leaves the sphere as it was
}

TEST(Simulation, AGrowthFillPlacesEverySphereAtFullSizeWithSmallOverlaps) {
  ThreadPool pool(1);
  Simulation sim(paperBox(Vec3(3e-3, 3e-3, 8e-3)), pool);
  GrowthFillSpec spec;
  spec.count = 600;
  spec.radius_m = kRadius;
  spec.grow_phi = 0.56;
  spec.insert_phi = 0.25;
  spec.grow_steps = 2000;
  spec.increments = 40;
  int heard = 0;
  spec.increment_done = [&](int k) { EXPECT_EQ(k, ++heard); };
  const GrowthFillResult r = fillByGrowth(sim, spec);
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(heard, 40);
  EXPECT_EQ(r.steps, 2000u);
  // The region holds 600 spheres at 0.56: 600 V / (0.56 x 9 mm^2).
  EXPECT_NEAR(r.top_m, 600 * sphereVolume(kRadius) / (0.56 * 9e-6), 1e-12);
  const auto& p = sim.particles();
  ASSERT_EQ(p.size(), 600u);
  double worst_overlap = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(p.radius[i], kRadius, 1e-15 * kRadius);
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      Vec3 d = p.position(static_cast<ParticleIndex>(i)) - p.position(static_cast<ParticleIndex>(j));
      d.y() -= 3e-3 * std::round(d.y() / 3e-3);  // periodic y
      worst_overlap = std::max(worst_overlap, 2 * kRadius - d.norm());
    }
  }
  // Grown 0.79 -> 1 in 40 increments of 50 steps, each overlap relaxes as it grows: the worst is
  // a contact under the bed's weight, a few percent of r (a blow-up is declared at 25%).
  EXPECT_LT(worst_overlap, 0.05 * kRadius);

  // A stop, heard after an increment, leaves the fill unfinished, the spheres still small; the
  // fill resumed after the increments done ends where the unbroken one did, bit for bit.
  Simulation stopped(paperBox(Vec3(3e-3, 3e-3, 8e-3)), pool);
  int asked = 0;
  spec.increment_done = {};
  spec.stop = [&] { return ++asked > 2; };
  const GrowthFillResult s = fillByGrowth(stopped, spec);
  EXPECT_TRUE(s.stopped);
  EXPECT_EQ(s.steps, 150u);  // three increments of 50 steps: the third ask said stop
  EXPECT_LT(stopped.particles().radius[0], 0.81 * kRadius);
  spec.stop = {};
  spec.increments_done = 3;
  const GrowthFillResult rest = fillByGrowth(stopped, spec);
  EXPECT_FALSE(rest.stopped);
  EXPECT_EQ(rest.steps, 2000u - 150u);
  ASSERT_EQ(stopped.particles().size(), p.size());
  EXPECT_EQ(stopped.particles().z, p.z);
  EXPECT_EQ(stopped.particles().vx, p.vx);
  EXPECT_EQ(stopped.particles().radius, p.radius);
  spec.increments_done = 41;
  EXPECT_THROW(fillByGrowth(stopped, spec), InputError);
}

// Thread-count independence: the same body run at any thread count gives bitwise equal states.
// Three and five threads put chunk borders inside the bed, where pairs cross between threads
// (ForceLoop.cpp).
using poreflow::testing::stirredPourState;

TEST(Simulation, BitwiseIdenticalAtAnyThreadCount) {
  for (double mu_r : {0.3, 0.0}) {  // with and without the rolling sweep
    SCOPED_TRACE("mu_r = " + std::to_string(mu_r));
    const auto a = stirredPourState(1, mu_r);
    EXPECT_EQ(a, stirredPourState(1, mu_r));
    for (int threads : {2, 3, 5}) {
      SCOPED_TRACE("threads = " + std::to_string(threads));
      const auto b = stirredPourState(threads, mu_r);
      ASSERT_EQ(a.size(), b.size());
      EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
    }
  }
}

// LIGGGHTS's rolling choices (unguarded, untwisting: they read the present spins and the
// pairs' normals in the rolling sweep) and its Coulomb cap keep the trajectory independent of the
// thread count too.
TEST(Simulation, BitwiseIdenticalAtAnyThreadCountUnderTheLiggghtsSwitches) {
  contact::ModelSwitches model;
  model.coulomb_cap = contact::ModelSwitches::CoulombCap::Spring;
  model.rolling_normal_force = contact::ModelSwitches::RollingNormalForce::Elastic;
  model.rolling_guard = false;
  model.rolling_resists_twist = false;
  const auto a = stirredPourState(1, 0.3, model);
  EXPECT_NE(a, stirredPourState(1, 0.3));  // the switches act
  for (int threads : {2, 3}) {
    SCOPED_TRACE("threads = " + std::to_string(threads));
    const auto b = stirredPourState(threads, 0.3, model);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  }
}

// Two spheres at one point before any step: the placement is at fault, not the time step, and
// the error says so (InitialStateError, an InputError, not a BlowUpError).
TEST(Simulation, ABadInitialStateIsNotABlowUp) {
  ThreadPool pool(1);
  Simulation sim(paperBox(), pool);
  sim.addParticle(Vec3(1.0e-3, 1.5e-3, 3e-3), Vec3::Zero(), Vec3::Zero(), kRadius, 0);
  sim.addParticle(Vec3(1.0e-3, 1.5e-3, 3e-3), Vec3::Zero(), Vec3::Zero(), kRadius, 0);
  try {
    sim.run(1);
    FAIL() << "two spheres at one point were accepted";
  } catch (const InitialStateError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad initial state"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("time step"), std::string::npos) << msg;
  }
}

TEST(Simulation, AHugeOpenBoxWithTwoSpheresRunsOnCellsForItsParticles) {
  // Two spheres in flight in a 4 m open box. A dense grid of cells of the spheres' size would
  // hold some 1e9 cells (8.6 GB of offsets, seconds per rebuild); the grid keeps the occupied
  // cells only, so this runs as fast as any two-sphere system.
  ThreadPool pool(1);
  SimulationConfig c = paperBox(Vec3(4, 4, 4));
  c.box.lo_m = Vec3(0, 0, 0);
  c.box.boundary = {Boundary::Open, Boundary::Open, Boundary::Open};
  Simulation sim(c, pool);
  sim.addParticle(Vec3(1, 2, 3), Vec3(0.5, 0, 0), Vec3::Zero(), kRadius, 0);
  sim.addParticle(Vec3(3, 2, 3), Vec3(-0.5, 0, 0), Vec3::Zero(), kRadius, 0);
  sim.run(2000);
  EXPECT_GT(sim.rebuildCount(), 100u);  // at 0.5 m/s half the skin is crossed every ~13 steps
  EXPECT_LE(sim.neighbourList().grid().storedCells(), 2u);
  EXPECT_NEAR(sim.particles().z[0], 3.0 - 0.5 * kG_m_per_s2 * std::pow(2000 * kDt, 2), 1e-9);
}
