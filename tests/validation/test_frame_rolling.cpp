// Validation: friction and rolling resistance on a strut of the frame, which the frame's other
// tests check only in the normal direction. A sphere launched without spin along the top of a
// straight horizontal strut slides, spins up and rolls to a stop, as on the floor
// (test_rolling.cpp), but with the strut's Hertz radius in the rolling torque.
//
// Set-up: a paper sphere (r = 0.15 mm, E = 1e7 Pa, nu = 0.3, rho = 2000 kg/m^3, e = 0.6,
// mu_s = 0.3, mu_r as stated) on the top line of a straight strut along x (radius rho = 0.06 mm,
// no taper), gravity -z, dt = 2.32e-6 s (0.2 Rayleigh time), launched at v0 = 0.05 m/s along +x
// from its equilibrium overlap. By symmetry it stays on the top line (no force along y).
//
// Closed forms (rigid sphere, point contact, N = m g; I = 2/5 m r^2). The rolling torque is
// mu_r N R with R the contact's Hertz radius (FrameContact.hpp): the geometric mean of
// R_across = r rho / (r + rho) and R_along = r, here R = 0.535 r.
//   sliding (slip s = v - omega r > 0):  v' = -mu_s g,  r omega' = (5/2) g (mu_s - mu_r R / r)
//   the slip ends at t_s = v0 / (g (mu_s + (5/2)(mu_s - mu_r R / r))), v_s = v0 - mu_s g t_s
//   rolling (s = 0):  (m + I / r^2) v' = -mu_r N R / r  ->  v' = -(5/7) mu_r g R / r
// Tolerances, from test_rolling.cpp's budget (the Hertz lever r - delta, delta/r ~ 2e-4 here; the
// tangential spring's transient at the end of sliding, ~1e-3 of v_s, decaying within a few
// 1e-4 s; velocity Verlet exact for constant forces): sliding deceleration 0.1%, spin-up 0.3%,
// rolling deceleration over 80% of the rolling phase 0.5% (measured: docs/validation.md). Using
// R = r (a wall's radius) instead of the strut's Hertz radius changes the rolling deceleration by
// 87%; mu_s on the total force
// instead of the spring, or a lost history, shows in the sliding phase by far more than 0.1%.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

#include "ImpactHarness.hpp"
#include "engine/core/Material.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/core/frame/Frame.hpp"

using namespace poreflow::engine;

namespace {

constexpr double kR = 1.5e-4, kStrut = 0.06e-3, kDt = 2.32e-6, kG = 9.81, kV0 = 0.05;
constexpr double kAxisY = 1.5e-3, kAxisZ = 1e-3;

struct Trace {
  std::vector<double> t, v, spin_r, y;
};

/// An open box with gravity -z and the paper's material.
SimulationConfig openBox(double mu_s, double mu_r, const contact::ModelSwitches& model) {
  SimulationConfig c;
  c.model = model;
  c.materials = {poreflow::validation::paperMaterial(0.6, mu_s, mu_r)};
  c.box.hi_m = Vec3(4e-3, 3e-3, 3e-3);
  c.box.boundary = {Boundary::Open, Boundary::Open, Boundary::Open};
  c.dt_s = kDt;
  return c;
}

/// One straight strut along x at (kAxisY, kAxisZ) from x_a to 3.8 mm, its node at a of radius r_a.
std::shared_ptr<frame::Frame> oneStrut(const SimulationConfig& c, double x_a, double r_a) {
  auto f = std::make_shared<frame::Frame>();
  f->hi_m = c.box.hi_m;
  const Vec3 a(x_a, kAxisY, kAxisZ), b(3.8e-3, kAxisY, kAxisZ);
  f->struts = {{a, b, kStrut, kStrut}};
  f->nodes = {{a, r_a}, {b, kStrut}};
  return f;
}

Trace launch(double mu_s, double mu_r, const contact::ModelSwitches& model = {}) {
  const SimulationConfig c = openBox(mu_s, mu_r, model);
  ThreadPool pool(1);
  Simulation sim(c, pool);
  sim.setFrame(oneStrut(c, 0.2e-3, kStrut), 0);
  // Start at the equilibrium overlap of the strut's Hertz radius, so the sphere does not bounce.
  const bool flat = model.frame_contact_radius == contact::ModelSwitches::FrameContactRadius::Sphere;
  const double r_e = flat ? kR : std::sqrt(kR * kR * kStrut / (kR + kStrut));
  const PairProperties pp = PairTable(c.materials)(0, 0);
  const double mass = 2000 * 4.0 / 3.0 * std::numbers::pi * kR * kR * kR;
  const double delta = std::pow(3.0 * mass * kG / (4.0 * pp.effective_modulus_Pa * std::sqrt(r_e)), 2.0 / 3.0);
  sim.addParticle(Vec3(0.8e-3, kAxisY, kAxisZ + kStrut + kR - delta), Vec3(kV0, 0, 0), Vec3::Zero(), kR, 0);
  Trace run;
  for (int s = 0; s < 60000; ++s) {
    const auto& p = sim.particles();
    run.t.push_back(sim.time());
    run.v.push_back(p.vx[0]);
    run.spin_r.push_back(p.wy[0] * kR);
    run.y.push_back(p.y[0]);
    sim.step();
  }
  return run;
}

double rate(const Trace& r, const std::vector<double>& y, double t0, double t1) {
  const auto k0 = static_cast<std::size_t>(std::llround(t0 / kDt)),
             k1 = static_cast<std::size_t>(std::llround(t1 / kDt));
  return (y[k1] - y[k0]) / (r.t[k1] - r.t[k0]);
}

}  // namespace

namespace {

/// The strut test's closed forms and checks, with the rolling lever R = R_over_r r.
void expectSlideSpinUpAndRoll(const contact::ModelSwitches& model, double R_over_r) {
  for (const double mu_r : {0.1, 0.2}) {
    const double mu_s = 0.3;
    const double spin_up = 2.5 * kG * (mu_s - mu_r * R_over_r);
    const double t_s = kV0 / (mu_s * kG + spin_up);
    const double v_s = kV0 - mu_s * kG * t_s;
    const double a_roll = -5.0 / 7.0 * mu_r * kG * R_over_r;
    const double t_stop = t_s + v_s / -a_roll;
    ASSERT_LT(t_stop, 60000 * kDt * 0.95);
    const Trace r = launch(mu_s, mu_r, model);
    const double slide = rate(r, r.v, 0.2 * t_s, 0.8 * t_s), spin = rate(r, r.spin_r, 0.2 * t_s, 0.8 * t_s);
    const double roll = rate(r, r.v, t_s + 0.1 * (t_stop - t_s), t_stop - 0.1 * (t_stop - t_s));
    std::printf(
        "mu_r %.1f: sliding %.5f (closed form %.5f) m/s^2, spin-up %.5f (%.5f), rolling %.5f (%.5f); "
        "v at 1.05 t_stop %.2e m/s\n",
        mu_r, slide, -mu_s * kG, spin, spin_up, roll, a_roll,
        r.v[static_cast<std::size_t>(std::llround(1.05 * t_stop / kDt))]);
    EXPECT_NEAR(slide, -mu_s * kG, 1e-3 * mu_s * kG);
    EXPECT_NEAR(spin, spin_up, 3e-3 * spin_up);
    EXPECT_NEAR(roll, a_roll, 5e-3 * -a_roll);
    // at rest after the stop, held by the rolling resistance; still on the top line
    EXPECT_LT(std::abs(r.v[static_cast<std::size_t>(std::llround(1.05 * t_stop / kDt))]), 1e-3 * kV0);
    for (const double y : r.y) ASSERT_EQ(y, kAxisY);
  }
}

}  // namespace

TEST(FrameRolling, ASphereOnAStrutSlidesSpinsUpAndRollsToAStopWithTheStrutsHertzRadius) {
  expectSlideSpinUpAndRoll({}, std::sqrt(kStrut / (kR + kStrut)));  // sqrt(R_across R_along) / r
}

// model.frame_contact_radius = "sphere" (LIGGGHTS's flat facets): the strut's touch takes the
// sphere's radius as its Hertz radius, so the same motion follows the floor's closed forms
// (R = r): the rolling deceleration is 1.87x the strut's.
TEST(FrameRolling, WithTheSphereRadiusSwitchAStrutRollsLikeAFlatFacet) {
  contact::ModelSwitches model;
  model.frame_contact_radius = contact::ModelSwitches::FrameContactRadius::Sphere;
  expectSlideSpinUpAndRoll(model, 1.0);
}

// model.frame_nodes = false: the joints' spheres are no contact surface. A sphere placed on a
// node beyond the strut's end (where only the node reaches it) rests there, with the node
// pushing m g; without the node it falls freely, z = z0 - g t^2 / 2 to rounding (the disc that
// then closes the strut's end has the strut's radius, half the node's, and stays out of reach).
TEST(FrameRolling, WithoutNodeSpheresASphereOnAJointFallsThrough) {
  for (const bool nodes : {true, false}) {
    contact::ModelSwitches model;
    model.frame_nodes = nodes;
    const SimulationConfig c = openBox(0.3, 0.3, model);
    ThreadPool pool(1);
    Simulation sim(c, pool);
    const Vec3 a(1.0e-3, kAxisY, kAxisZ);
    sim.setFrame(oneStrut(c, a.x(), 2.0 * kStrut), 0);  // a joint's node is wider than its struts
    // Straight above the node's centre at the equilibrium overlap of the node's Hertz radius;
    // the strut's top lies a strut radius lower, out of reach for the 26 um it falls.
    const double r_e = kR * 2.0 * kStrut / (kR + 2.0 * kStrut);
    const double mass = 2000 * 4.0 / 3.0 * std::numbers::pi * kR * kR * kR;
    const PairProperties pp = PairTable(c.materials)(0, 0);
    const double delta = std::pow(3.0 * mass * kG / (4.0 * pp.effective_modulus_Pa * std::sqrt(r_e)), 2.0 / 3.0);
    const double z0 = kAxisZ + 2.0 * kStrut + kR - delta;
    sim.addParticle(Vec3(a.x(), kAxisY, z0), Vec3::Zero(), Vec3::Zero(), kR, 0);
    const int steps = 1000;
    for (int k = 0; k < steps; ++k) sim.step();
    const double t = sim.time(), z = sim.particles().z[0];
    std::printf("frame_nodes %d: z fell by %.4g um in %.4g s (free fall %.4g um)\n", nodes, 1e6 * (z0 - z), t,
                1e6 * 0.5 * kG * t * t);
    if (nodes) {
      EXPECT_LT(std::abs(z - z0), 1e-3 * delta);  // held at its equilibrium
    } else {
      EXPECT_NEAR(z0 - z, 0.5 * kG * t * t, 1e-9 * 0.5 * kG * t * t);
    }
  }
}
