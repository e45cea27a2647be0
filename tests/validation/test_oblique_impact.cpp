/// @file test_oblique_impact.cpp
/// Oblique impacts of a sphere on a fixed wall (normal +z) through the real engine, gravity off,
/// paper material (E = 1e7 Pa, nu = 0.3, rho = 2000 kg/m^3, dp = 0.3 mm), mu_s = 0.3,
/// mu_r = 0 (rolling resistance off, to isolate sliding), no initial spin, normal approach speed
/// v_n = 0.2 m/s, tangential speed v_x = v_n tan(angle), angle from the normal.
///
/// Compared against
///  - rigid-body impulse theory in gross sliding,
///  - an independent RK4 integration of the same 2-D one-contact equations
///    (ReferenceIntegrator.hpp, integrateObliqueImpact): normal Hertz + damping, Mindlin spring
///    delta_t with k_T = 8 G* sqrt(R delta), dashpot eta_T, Coulomb cap mu_s |F_N| with the reset
///    delta_t = -(F_capped - eta_T v_t)/k_T, lever arm r - delta.
///
/// Rigid-body result (sliding throughout, normal impulse J_n = m (1 + e_n) v_n, friction impulse
/// mu_s J acting against the slip, J = integral |F_N| dt; J = J_n when F_N >= 0 throughout):
///   v_x' = v_x - mu_s J / m                 -> v_x'/v_x = 1 - mu_s (1 + e_n) v_n / v_x
///   omega_y' = r mu_s J / I = (5/2) mu_s J / (m r)  -> (5/2) mu_s (1 + e_n) v_n / r
///   contact point v_t = v_x - r omega_y:   v_t'/v_t = 1 - (7/2) mu_s (1 + e_n) v_n / v_t
/// valid while v_t' >= 0, i.e. tan(angle) >= (7/2) mu_s J/(m v_n) (63.4 deg for e = 0.9).
/// Signs as in the engine: contact-point velocity v - (r - delta)(omega x n), torque
/// -(r - delta) n x F_t; for n = +z, F_t along x these give v_t = v_x - (r - delta) omega_y and
/// I d(omega_y)/dt = -(r - delta) F_t.
///
/// Step: dt = t_c(v_n)/N, t_c the Hertz duration; N = 100 (practical) and N = 800 (convergence).
/// The engine integrates the spring as a discrete history (delta_t += v_t dt per step, reset on
/// sliding), a first-order scheme: its difference from the reference is O(dt), checked to shrink.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>
#include <vector>

#include "ImpactHarness.hpp"
#include "ReferenceIntegrator.hpp"

namespace pv = poreflow::validation;

namespace {

constexpr double kVn = 0.2;
constexpr double kMu = 0.3;

double vxFor(double angle_deg) { return kVn * std::tan(angle_deg * std::numbers::pi / 180.0); }

struct Case {
  double e;
  bool tensile;
  bool dashpot;
  double angle_deg;
};

std::string describe(const Case& c) {
  std::ostringstream os;
  os << "e = " << c.e << " tensile = " << c.tensile << " tangential_dashpot = " << c.dashpot
     << " angle = " << c.angle_deg;
  return os.str();
}

pv::ObliqueImpactResult reference(const Case& c, double steps = 5e4) {
  auto rc = pv::wallContact(c.e, c.tensile, kMu);
  rc.tangential_dashpot = c.dashpot;
  return pv::integrateObliqueImpact(rc, kVn, vxFor(c.angle_deg), 0.0, steps);
}

pv::EngineImpact engine(const Case& c, double n) {
  return pv::runWallImpact(pv::paperMaterial(c.e, kMu, 0.0), c.tensile, kVn, vxFor(c.angle_deg), n, 0.0, c.dashpot);
}

/// Dimensionless outcomes: v_x'/v_x, omega' r / v_n, v_t'/v_t (v_t = v_x before the impact).
struct Outcome {
  double vx, omega, vt;
};
Outcome outcome(const pv::ObliqueImpactResult& r, double vx) {
  return {r.vx_out / vx, r.omega_out * pv::kRadius / kVn, r.vt_out / vx};
}
Outcome outcome(const pv::EngineImpact& r, double vx) {
  return {r.vx_out / vx, r.omega_out * pv::kRadius / kVn, r.vt_out / vx};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The reference is converged in its own step wherever the comparisons below use it.
// ---------------------------------------------------------------------------------------------
TEST(ObliqueReference, Converged) {
  for (double e : {0.6, 0.9})
    for (bool tensile : {true, false})
      for (bool dashpot : {true, false})
        for (double a : {5.0, 45.0, 70.0}) {  // stick, partial slip, gross sliding
          const Case c{e, tensile, dashpot, a};
          const Outcome o1 = outcome(reference(c, 5e4), vxFor(a));
          const Outcome o2 = outcome(reference(c, 1e5), vxFor(a));
          // First order in h through the sliding reset (the measured difference:
          // docs/validation.md). The engine comparisons below use tolerances >= 2e-3, so 1e-4
          // here is ample.
          EXPECT_NEAR(o1.vx, o2.vx, 1e-4) << describe(c);
          EXPECT_NEAR(o1.omega, o2.omega, 1e-4) << describe(c);
          EXPECT_NEAR(o1.vt, o2.vt, 1e-4) << describe(c);
        }
}

// ---------------------------------------------------------------------------------------------
// Gross sliding against rigid-body impulse theory. The tangential dashpot is switched off
// (model.tangential_dashpot = false) to isolate Coulomb sliding: with it on, the dashpot force
// at contact onset exceeds the cap, and with the literal reset of Eq. B2c that stored a large,
// wrongly signed elongation that cut the friction impulse (docs/validation.md);
// PaperLawGrossSlidingGivesFullFrictionImpulse below checks the law with the dashpot on.
// J = sum |F_N| dt over the engine's contact steps, which for velocity Verlet is exactly the
// momentum the force transferred (each force is applied as two half kicks).
// Tolerances:
//  - friction impulse m (v_x - v_x') within [0.98, 1.002] of mu_s J: it falls short only by the
//    stick phase at onset while the spring builds up to the cap (reference: 0.5% at 60 deg, less
//    above) plus the engine's O(dt) history error;
//  - spin: the engine's torque lever is r - delta, not r, so omega' is smaller than the rigid
//    value by the force-weighted mean delta/r, about 0.75 delta_max/r = 1.5% here
//    (delta_max/r = 0.020 at 0.2 m/s): allow [1 - delta_max/r - 0.01, 1 + 0.002];
//  - v_t'/v_t follows from the two: 0.02 absolute.
//  - clamped F_N (>= 0): J must equal m (1 + e_n) v_n, e_n the realised normal restitution,
//    to 1e-9 (the same momentum, summed two ways).
// ---------------------------------------------------------------------------------------------
TEST(ObliqueImpact, GrossSlidingMatchesRigidBody) {
  const double m = pv::sphereMass();
  const auto th = pv::hertzTheory(pv::effectiveModulus(), pv::kRadius, m, kVn);
  const double lever_deficit = th.delta_max_m / pv::kRadius;
  std::ostringstream table;
  table << std::fixed << std::setprecision(4)
        << "\nGross sliding, tangential dashpot off, mu_s = 0.3, v_n = 0.2 m/s, engine N = 100\n"
        << "| e | tensile | angle | vx'/vx engine | ref | rigid | omega r/vn engine | ref | rigid |"
           " vt'/vt engine | ref | rigid |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (double e : {0.6, 0.9})
    for (bool tensile : {true, false})
      for (double a : {65.0, 70.0, 75.0, 80.0, 85.0}) {
        const Case c{e, tensile, false, a};
        const double vx = vxFor(a);
        const auto r = engine(c, 100);
        const Outcome eo = outcome(r, vx);
        const Outcome ro = outcome(reference(c), vx);
        const double j = r.abs_normal_impulse_Ns;
        const double e_n = r.vn_out / kVn;
        if (!tensile) {
          EXPECT_NEAR(j / (m * (1 + e_n) * kVn), 1.0, 1e-9) << describe(c);
        }
        const Outcome rigid{1.0 - kMu * j / (m * vx), 2.5 * kMu * j / (m * kVn), 1.0 - 3.5 * kMu * j / (m * vx)};
        ASSERT_GT(rigid.vt, 0.0) << "not gross sliding: " << describe(c);
        const double impulse_ratio = (1.0 - eo.vx) / (kMu * j / (m * vx));
        EXPECT_GT(impulse_ratio, 0.98) << describe(c);
        EXPECT_LT(impulse_ratio, 1.002) << describe(c);
        EXPECT_GT(eo.omega / rigid.omega, 1.0 - lever_deficit - 0.01) << describe(c);
        EXPECT_LT(eo.omega / rigid.omega, 1.002) << describe(c);
        EXPECT_NEAR(eo.vt, rigid.vt, 0.02) << describe(c);
        table << "| " << e << " | " << tensile << " | " << a << " | " << eo.vx << " | " << ro.vx << " | " << rigid.vx
              << " | " << eo.omega << " | " << ro.omega << " | " << rigid.omega << " | " << eo.vt << " | " << ro.vt
              << " | " << rigid.vt << " |\n";
      }
  std::cout << table.str();
}

// ---------------------------------------------------------------------------------------------
// The paper's law (tangential dashpot on) in gross sliding: the friction impulse is the full
// rigid-body value mu_s J. (With the literal reset delta_t = -(F_cap - eta_T v_t)/k_T it fell
// short at e = 0.6 (docs/validation.md): at contact onset F_N is all damping, |eta_T v_t| /
// (mu_s |F_N|) -> 0.907 tan(angle)/mu_s > 1, the first step slid and the reset stored delta_t ~
// delta^(-1/4) pushing the contact point forward. The engine now lets the spring alone decide
// sliding, see engine/core/contact/TangentialMindlin.hpp.) Reference tolerance 1e-3 on R: the
// reset is first order in the reference's step h = t_c/5e4 (the measured R: docs/validation.md).
// ---------------------------------------------------------------------------------------------
TEST(ObliqueImpact, PaperLawGrossSlidingGivesFullFrictionImpulse) {
  // Ratio R = m (v_x - v_x') / (mu_s J), J = integral |F_N| dt (= J_n for clamped F_N).
  // Engine tolerance 0.01 on R at N = 800: R's error is the v_x'/v_x error (2e-3 at N = 800, see
  // EngineMatchesReference) divided by mu_s J/(m v_x) >= 0.2 here. At N = 100 the engine's R
  // runs high (docs/validation.md): printed but not asserted.
  const double m = pv::sphereMass();
  std::ostringstream table;
  table << std::fixed << std::setprecision(4)
        << "\nGross sliding, paper law (tangential dashpot on): friction impulse / (mu_s J),"
           " J = integral |F_N| dt\n"
        << "| e | angle | clamped: reference | engine N=100 | N=800 |"
           " tensile: reference | engine N=100 | N=800 |\n|---|---|---|---|---|---|---|---|\n";
  for (double e : {0.6, 0.9})
    for (double a : {65.0, 70.0, 80.0, 85.0}) {
      const double vx = vxFor(a);
      table << "| " << e << " | " << a;
      for (bool tensile : {false, true}) {
        const Case c{e, tensile, true, a};
        const auto rr = reference(c);
        const auto e100 = engine(c, 100);
        const auto e800 = engine(c, 800);
        // The reference's J: clamped, J_n = m (1 + e_n) v_n; tensile, the engine's sum |F_N| dt
        // at N = 800 (the same normal law; its sum converges like e_n, to ~1e-4).
        const double j_ref = tensile ? e800.abs_normal_impulse_Ns : m * (1.0 + rr.vn_out / kVn) * kVn;
        const double r_ref = m * (vx - rr.vx_out) / (kMu * j_ref);
        const double r100 = m * (vx - e100.vx_out) / (kMu * e100.abs_normal_impulse_Ns);
        const double r800 = m * (vx - e800.vx_out) / (kMu * e800.abs_normal_impulse_Ns);
        SCOPED_TRACE(describe(c));
        EXPECT_NEAR(r_ref, 1.0, 1e-3);
        EXPECT_NEAR(r800, r_ref, 0.01);
        table << " | " << r_ref << " | " << r100 << " | " << r800;
      }
      table << " |\n";
    }
  std::cout << table.str();
}

// ---------------------------------------------------------------------------------------------
// Engine against the reference over the range of angles, both clamp settings, dashpot on and
// off. Angles 15-40 deg with the dashpot on are covered by PartialSlipOnsetConvergesWithStep
// (below); they were left out here while the literal reset made them depend on dt.
// Tolerances, from the first-order discrete history (the measured maxima: docs/validation.md):
//  - N = 800: v_x'/v_x 2e-3, omega r/v_n 4e-3, v_t'/v_t 5e-3;
//  - N = 100, dashpot off: 0.012, 0.008, 0.04;
//  - N = 100, dashpot on: 0.03, 0.1, 0.1. The large errors are at
//    50-60 deg, e = 0.6: the onset reset stores delta_t ~ delta_1^(-1/4), delta_1 the first
//    step's overlap, which at N = 100 is far from its converged effect;
//  - and N = 800 must be at least 2x closer than N = 100 in v_t'/v_t (first order predicts 8x)
//    unless N = 100 is already within 1e-3.
// ---------------------------------------------------------------------------------------------
TEST(ObliqueImpact, EngineMatchesReference) {
  std::vector<Case> cases;
  for (double e : {0.6, 0.9})
    for (bool tensile : {true, false}) {
      for (double a : {2.0, 5.0, 10.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 85.0})
        cases.push_back({e, tensile, true, a});
      for (double a : {5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 85.0}) cases.push_back({e, tensile, false, a});
    }
  std::ostringstream table;
  table << std::fixed << std::setprecision(4)
        << "\nOblique impact, mu_s = 0.3, v_n = 0.2 m/s: reference | engine N=100 | engine N=800\n"
        << "| e | tensile | dashpot | angle | vx'/vx | omega r/vn | vt'/vt |\n|---|---|---|---|---|---|---|\n";
  for (const Case& c : cases) {
    const double vx = vxFor(c.angle_deg);
    const Outcome ro = outcome(reference(c), vx);
    const Outcome e100 = outcome(engine(c, 100), vx);
    const Outcome e800 = outcome(engine(c, 800), vx);
    SCOPED_TRACE(describe(c));
    EXPECT_NEAR(e800.vx, ro.vx, 2e-3);
    EXPECT_NEAR(e800.omega, ro.omega, 4e-3);
    EXPECT_NEAR(e800.vt, ro.vt, 5e-3);
    const double t_vx = c.dashpot ? 0.03 : 0.012, t_w = c.dashpot ? 0.1 : 0.008, t_vt = c.dashpot ? 0.1 : 0.04;
    EXPECT_NEAR(e100.vx, ro.vx, t_vx);
    EXPECT_NEAR(e100.omega, ro.omega, t_w);
    EXPECT_NEAR(e100.vt, ro.vt, t_vt);
    const double d100 = std::abs(e100.vt - ro.vt), d800 = std::abs(e800.vt - ro.vt);
    if (d100 > 1e-3) {
      EXPECT_LT(d800, 0.5 * d100);
    }
    table << "| " << c.e << " | " << c.tensile << " | " << c.dashpot << " | " << c.angle_deg << " | " << ro.vx << " / "
          << e100.vx << " / " << e800.vx << " | " << ro.omega << " / " << e100.omega << " / " << e800.omega << " | "
          << ro.vt << " / " << e100.vt << " / " << e800.vt << " |\n";
  }
  std::cout << table.str();
}

// ---------------------------------------------------------------------------------------------
// Small angles: tangential compliance. The contact sticks (trial force below the cap) and the
// contact point oscillates on the tangential spring: its velocity reverses DURING the contact
// (v_t,min < 0), which a rigid contact cannot do (rigid sticking would end at v_t' = 0, rolling).
// In this law, for nu = 0.3, k_T/k_n = 4 G*/E* = 2(1-nu)/(2-nu) = 0.82 and the contact point's
// effective mass is m/(1 + m r^2/I) = 2m/7, so the tangential oscillation runs sqrt(3.5 * 0.82 *
// 3/2) ~ 2.1 times faster than the normal one (secant normal stiffness 2/3 k_n): it completes
// about a full period, and at the smallest angles v_t is positive again at rebound (0.10 v_t at
// e = 0.6, 0.65 v_t at e = 0.9). The Maw-Barber-Fawcett rebound reversal (v_t' opposite to v_t)
// appears at intermediate angles, between stick and gross sliding (ReboundReversal below).
// Tolerances (N = 100): v_t,min and v_t' within 0.03 v_t, the O(dt) history error (at 2 deg it
// is larger at N = 100 and shrinks at N = 800: see EngineMatchesReference); sticking: fewer than
// 10% of the contact steps at the cap, in the reference and the engine (a few are: the cap
// mu_s |F_N| passes through zero where the tensile F_N changes sign near the end of the
// contact, and the spring slips there). The measured values: docs/validation.md.
// ---------------------------------------------------------------------------------------------
TEST(ObliqueImpact, SmallAngleTangentialCompliance) {
  for (double e : {0.6, 0.9})
    for (double a : {5.0, 10.0}) {
      const Case c{e, true, true, a};
      const double vx = vxFor(a);
      const auto rr = reference(c);
      const auto er = engine(c, 100);
      SCOPED_TRACE(describe(c));
      EXPECT_LT(rr.slide_fraction, 0.1);  // sticks
      EXPECT_LT(static_cast<double>(er.slide_steps), 0.1 * static_cast<double>(er.contact_steps));
      EXPECT_LT(rr.vt_min / vx, -0.5);  // the contact point runs backwards during the contact
      EXPECT_NEAR(er.vt_min / vx, rr.vt_min / vx, 0.03);
      EXPECT_GT(rr.vt_out / vx, 0.05);  // and forwards again at rebound
      EXPECT_NEAR(er.vt_out / vx, rr.vt_out / vx, 0.03);
      // Rigid sticking would end rolling, v_x' = 5/7 v_x; the spring gives part of its energy
      // back, so v_x' lies above that (reference 0.75 at e = 0.6, 0.90 at e = 0.9) and below v_x.
      EXPECT_GT(er.vx_out / vx, 5.0 / 7.0);
      EXPECT_LT(er.vx_out / vx, 1.0);
      std::cout << "[compliance] e=" << e << " angle=" << a << "  vt_min/vt ref " << rr.vt_min / vx << " engine "
                << er.vt_min / vx << "  vt'/vt ref " << rr.vt_out / vx << " engine " << er.vt_out / vx << "\n";
    }
}

// ---------------------------------------------------------------------------------------------
// Rebound reversal: at intermediate angles the contact point leaves the wall moving backwards,
// v_t'/v_t < 0 (reference: -0.19..-0.33). The engine at N = 100 must show the reversal with
// the N = 100 tolerances of EngineMatchesReference. Where the reference gives v_t'/v_t < -0.15
// the engine's sign is then guaranteed for the dashpot-off cases (tolerance 0.04); for the
// dashpot-on cases only e = 0.9 is asserted on sign (its errors there are small against the
// reversal: docs/validation.md).
// ---------------------------------------------------------------------------------------------
TEST(ObliqueImpact, ReboundReversal) {
  const std::vector<Case> cases = {{0.9, true, true, 45.0},  {0.9, true, true, 50.0},  {0.9, false, true, 45.0},
                                   {0.6, true, false, 20.0}, {0.6, true, false, 30.0}, {0.6, true, false, 40.0},
                                   {0.9, true, false, 30.0}, {0.9, true, false, 40.0}};
  for (const Case& c : cases) {
    const double vx = vxFor(c.angle_deg);
    const auto rr = reference(c);
    const auto er = engine(c, 100);
    SCOPED_TRACE(describe(c));
    EXPECT_LT(rr.vt_out / vx, -0.15);
    EXPECT_LT(er.vt_out / vx, -0.1);
    EXPECT_NEAR(er.vt_out / vx, rr.vt_out / vx, 0.04);
    std::cout << "[reversal] " << describe(c) << "  vt'/vt ref " << rr.vt_out / vx << " engine " << er.vt_out / vx
              << "\n";
  }
}

// ---------------------------------------------------------------------------------------------
// Partial slip at contact onset converges with the step. This held the engine to the fix of
// the tangential law: with the literal reset delta_t = -(F_cap - eta_T v_t)/k_T, at onset
// |eta_T v_t|/(mu_s |F_N|) -> 0.907 tan(angle)/mu_s > 1 (angle > 18 deg at mu_s = 0.3), the first
// step slid and stored delta_t ~ delta_1^(-1/4) ~ dt^(-1/4), without limit as dt -> 0 (the
// engine's v_t'/v_t drifted with N: docs/validation.md).
// Now the spring alone decides sliding (engine/core/contact/TangentialMindlin.hpp) and the reference
// integrator resets the same way.
// ---------------------------------------------------------------------------------------------
TEST(ObliqueImpact, PartialSlipOnsetConvergesWithStep) {
  for (double a : {20.0, 25.0, 30.0}) {
    const Case c{0.6, true, true, a};
    const double vx = vxFor(a);
    const double vt100 = engine(c, 100).vt_out / vx;
    const double vt6400 = engine(c, 6400).vt_out / vx;
    // First order in dt would put N = 100 within ~0.03 of the converged value (as it is at all
    // other angles and with the dashpot off).
    EXPECT_NEAR(vt100, vt6400, 0.03) << describe(c);
    const double ref1 = reference(c, 5e4).vt_out / vx;
    const double ref2 = reference(c, 4e5).vt_out / vx;
    EXPECT_NEAR(ref1, ref2, 1e-3) << describe(c);
  }
}
