// Validation: the tangential and rolling parts of the sphere-sphere contact, which the head-on
// and sphere-wall impacts leave untested: the other sphere's lever in the contact-point
// velocity, the friction torque on both spheres, and the pair's rolling torque.
//
// Set-up: two paper spheres (r = 0.15 mm, E = 1e7 Pa, nu = 0.3, rho = 2000 kg/m^3, e = 0.6) meet
// head on along x, each at half the relative speed v, gravity off, in an open box (the impact
// harness's), F_N clamped at zero as in test_oblique_impact.cpp's rigid-body comparison (with
// the tensile end of a contact, the cap's integral mu_s int |F_N| dt exceeds mu_s J: by 4.5% here).
// n points from b to a (-x).
//
// Reference, rigid-body impulse theory for gross sliding: the spheres' spins about y make the
// contact points slip along z at s = v_bz - v_az + r (w_a + w_b) (the surface of a at +r x moves
// at v_a + w_a x r x = v_a - r w_ay z, that of b at -r x at v_b + r w_by z). While s keeps its
// sign, friction is mu_s times the normal impulse J, opposing the slip:
//     m dv_az = +mu_s J,  m dv_bz = -mu_s J,  I dw_ay = I dw_by = -r mu_s J,
// and s drops by (2/m + 2 r^2/I) mu_s J = 7 mu_s J / m. J = -m dv_ax is measured. The slip used,
// r w = 5 v, stays positive: 7 mu_s J / m <= 7 x 0.3 x 1.6 x v/2 = 1.68 v.
// Tolerances as in test_oblique_impact.cpp (GrossSlidingMatchesRigidBody): the friction impulse
// within [0.98, 1.002] of mu_s J (the spring's build-up to the cap at onset, and O(dt) history),
// plus, above, the normal force's share along z: the spheres slide past each other during the
// contact, so the line of centres tilts by up to the angle theta it has when they part, and
// the normal impulse adds at most theta J along z (0.5% of mu_s J here; rigid-body theory has
// no tilt);
// the spin change within [1 - delta_max/r - 0.01, 1 + 0.002] of the rigid value (the engine's
// lever is r - delta/2, not r). A missing or wrongly signed lever of the other sphere gives no
// friction or friction of the wrong sign: 100% or 200% off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "ImpactHarness.hpp"

using namespace poreflow::validation;

namespace {

struct PairOutcome {
  double dvx_a = 0;             // a's change of velocity along x (J = -m dvx_a: a bounces back)
  double dvz_a = 0, dvz_b = 0;  // tangential
  double dwy_a = 0, dwy_b = 0;  // spins about y
  double delta_max_m = 0;
  double tilt = 0;  // z component of the unit normal (b to a) when they part
};

/// Spheres a (left, +x at v/2) and b (right, -x at v/2) with spins about y; the velocities and
/// spins after they part. The tangential dashpot is the paper's (on).
PairOutcome collide(double v, double w_a, double w_b, double mu_s) {
  const HertzTheory th = hertzTheory(effectiveModulus(), 0.5 * kRadius, 0.5 * sphereMass(), v);
  const double dt = th.duration_s / 400;
  // F_N clamped at 0 (no tensile end of contact), so that the cap mu_s |F_N| integrates to
  // mu_s J with J the momentum exchanged along the normal.
  eng::SimulationConfig cfg = impactConfig(paperMaterial(0.6, mu_s), dt, false);
  eng::ThreadPool pool(1);
  eng::Simulation sim(cfg, pool);
  const double gap = 2.5 * v * dt, x0 = 1e-3;
  const auto a = sim.addParticle(eng::Vec3(x0 - kRadius - 0.5 * gap, 0, 0), eng::Vec3(0.5 * v, 0, 0),
                                 eng::Vec3(0, w_a, 0), kRadius, 0);
  const auto b = sim.addParticle(eng::Vec3(x0 + kRadius + 0.5 * gap, 0, 0), eng::Vec3(-0.5 * v, 0, 0),
                                 eng::Vec3(0, w_b, 0), kRadius, 0);
  PairOutcome out;
  bool touched = false;
  for (int s = 0; s < 20000; ++s) {
    sim.step();
    const auto& p = sim.particles();
    const auto ia = *sim.indexOf(a), ib = *sim.indexOf(b);
    const double overlap = 2 * kRadius - (p.position(ib) - p.position(ia)).norm();
    out.delta_max_m = std::max(out.delta_max_m, overlap);
    if (overlap > 0) touched = true;
    if (touched && overlap <= 0) {  // parted: no force acts any more (gravity off)
      out.dvx_a = p.vx[ia] - 0.5 * v;
      out.dvz_a = p.vz[ia];
      out.dvz_b = p.vz[ib];
      out.dwy_a = p.wy[ia] - w_a;
      out.dwy_b = p.wy[ib] - w_b;
      out.tilt = (p.position(ia) - p.position(ib)).normalized().z();
      return out;
    }
  }
  ADD_FAILURE() << "the spheres did not part";
  return out;
}

}  // namespace

TEST(PairContact, TheOtherSpheresSpinDrivesFrictionOnBoth) {
  const double v = 0.2, mu_s = 0.3, m = sphereMass(), inertia = 0.4 * m * kRadius * kRadius;
  // Only b spins: the slip is b's lever term alone, r w_b = 5 v.
  for (const double sign : {1.0, -1.0}) {
    const PairOutcome o = collide(v, 0.0, sign * 5 * v / kRadius, mu_s);
    const double J = -m * o.dvx_a, friction = mu_s * J;
    const double spin = kRadius * friction / inertia;
    std::printf(
        "w_b %+.0f rad/s: J %.4g N s, m dv_az / (mu_s J) %.5f, m dv_bz / (mu_s J) %.5f, "
        "dw_a / rigid %.5f, dw_b / rigid %.5f, delta_max/r %.4f, tilt %.2e\n",
        sign * 5 * v / kRadius, J, m * o.dvz_a / friction, m * o.dvz_b / friction, -o.dwy_a / (sign * spin),
        -o.dwy_b / (sign * spin), o.delta_max_m / kRadius, o.tilt);
    ASSERT_GT(J, 0.0);
    const double lever = 1 - o.delta_max_m / kRadius - 0.01;
    EXPECT_GE(sign * m * o.dvz_a / friction, 0.98);  // a is dragged along the slip
    EXPECT_LE(sign * m * o.dvz_a / friction, 1.002 + std::abs(o.tilt) / mu_s);
    EXPECT_NEAR(o.dvz_a, -o.dvz_b, 1e-12 * v);    // momentum: equal and opposite
    for (const double dw : {o.dwy_a, o.dwy_b}) {  // both spins turn the same way
      EXPECT_GE(-dw / (sign * spin), lever);
      EXPECT_LE(-dw / (sign * spin), 1.002);
    }
  }
}

// Spheres spinning the opposite ways at r w roll on each other: the contact points move
// together, so no friction acts, whatever mu_s, and every spin and tangential velocity stays.
// Spinning the same way instead, they slip at 2 r w, and friction acts as above.
TEST(PairContact, CounterRotatingSpheresRollOnEachOtherWithoutFriction) {
  const double v = 0.2, w = 3 * v / kRadius;
  const PairOutcome rolling = collide(v, w, -w, 0.5);
  EXPECT_NEAR(rolling.dvz_a, 0.0, 1e-12 * v);
  EXPECT_NEAR(rolling.dwy_a, 0.0, 1e-12 * w);
  EXPECT_NEAR(rolling.dwy_b, 0.0, 1e-12 * w);
  const PairOutcome slipping = collide(v, w, w, 0.5);
  EXPECT_GT(slipping.dvz_a, 0.1 * v);
}

// The pair's rolling torque (Eq. B2d): M_R = mu_r |F_N| R on a, opposing the relative spin
// w_a - w_b, and -M_R on b, with R the reduced radius r r / (r + r) = r/2 (the engine's reading
// of the paper's R; a wall gets the sphere's radius, test_rolling.cpp). mu_s = 0 removes the
// tangential force, so the torques are the rolling torque alone. Two spheres at rest, overlapping
// by 1e-3 r, a spinning at 1000 rad/s, far above the CDT guard's stopping spin: the first step's
// torques are checked against F_N read off the same step, to rounding (1e-12).
TEST(PairContact, RollingTorqueIsMuRTimesTheNormalForceTimesTheReducedRadius) {
  for (const double mu_r : {0.1, 0.3}) {
    const double dt = 1e-7;
    eng::SimulationConfig cfg = impactConfig(paperMaterial(0.6, 0.0, mu_r), dt, true);
    eng::ThreadPool pool(1);
    eng::Simulation sim(cfg, pool);
    const double x0 = 1e-3, overlap = 1e-3 * kRadius;
    const auto a = sim.addParticle(eng::Vec3(x0 - kRadius + 0.5 * overlap, 0, 0), eng::Vec3::Zero(),
                                   eng::Vec3(0, 1000.0, 0), kRadius, 0);
    const auto b = sim.addParticle(eng::Vec3(x0 + kRadius - 0.5 * overlap, 0, 0), eng::Vec3::Zero(), eng::Vec3::Zero(),
                                   kRadius, 0);
    sim.step();
    const auto& p = sim.particles();
    const auto ia = *sim.indexOf(a), ib = *sim.indexOf(b);
    const double normal_force = std::abs(p.fx[ia]);
    const double expected = mu_r * normal_force * 0.5 * kRadius;
    ASSERT_GT(normal_force, 0.0);
    EXPECT_NEAR(p.ty[ia], -expected, 1e-12 * expected) << "mu_r " << mu_r;
    EXPECT_NEAR(p.ty[ib], expected, 1e-12 * expected) << "mu_r " << mu_r;
    EXPECT_EQ(p.tx[ia], 0.0);
    EXPECT_EQ(p.tz[ia], 0.0);
  }
}
