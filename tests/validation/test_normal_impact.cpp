/// @file test_normal_impact.cpp
/// Head-on impacts through the real engine (gravity off), paper material (E = 1e7 Pa, nu = 0.3,
/// rho = 2000 kg/m^3, dp = 0.3 mm):
///  - elastic (e = 1) sphere-wall and sphere-sphere impacts against Hertz theory (maximum
///    overlap, maximum force, contact duration) and conservation of kinetic energy / momentum;
///  - damped impacts, e = 0.3 / 0.6 / 0.9 at 0.05 / 0.2 / 1 m/s, for both settings of
///    model.tensile_normal_force, against an independent RK4 integration of the same one-contact
///    equation (ReferenceIntegrator.hpp); velocity independence; the table e_input -> e_realised.
///
/// Time step: dt = t_c(v) / N with t_c the Hertz duration at the impact speed, N = 100 steps per
/// contact unless a test says otherwise (the brief asks for >= 50; the elastic tests also run 50).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>
#include <vector>

#include "ImpactHarness.hpp"
#include "ReferenceIntegrator.hpp"
#include "engine/core/contact/ContactLaw.hpp"

namespace pv = poreflow::validation;
namespace eng = poreflow::engine;

namespace {

/// Exact Hertz duration constant 2 * integral_0^1 dx / sqrt(1 - x^(5/2)) = (4/5) B(2/5, 1/2).
const double kHertzDurationExact = 0.8 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);  // 2.9432752

constexpr double kSpeeds[] = {0.05, 0.2, 1.0};
constexpr double kRestitutions[] = {0.3, 0.6, 0.9};
constexpr double kStepsPerContact = 100.0;

/// Reference restitution for (e, setting), cached. The one-contact equation is scale invariant
/// (delta ~ v^(4/5), t ~ v^(-1/5) maps one speed onto another exactly), so e_realised depends on
/// e and the setting only; ReferenceIntegrator.ScaleInvariantAndConverged checks this.
double referenceRestitution(double e, bool tensile) {
  static std::map<std::pair<double, bool>, double> cache;
  const auto key = std::make_pair(e, tensile);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const double r = pv::integrateNormalImpact(pv::wallContact(e, tensile), 0.2).restitution;
  cache[key] = r;
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The reference itself: it must reproduce Hertz theory for e = 1, be converged in its step, and
// be speed independent, before it can judge the engine.
// ---------------------------------------------------------------------------------------------

TEST(ReferenceIntegrator, ReproducesHertzTheoryWhenElastic) {
  for (double v : kSpeeds) {
    const auto c = pv::wallContact(1.0, true);
    const auto th = pv::hertzTheory(c.e_star_Pa, c.r_star_m, c.m_star_kg, v);
    const auto r = pv::integrateNormalImpact(c, v);
    // RK4 at 5e4 steps per contact: the peak is sampled to (pi/(2 5e4))^2/2 ~ 5e-10 and the
    // integration error is ~1e-7 (the delta^(1/2) stiffness is not smooth at delta = 0).
    EXPECT_NEAR(r.delta_max_m / th.delta_max_m, 1.0, 1e-6) << "v = " << v;
    EXPECT_NEAR(r.force_max_N / th.force_max_N, 1.0, 1e-6) << "v = " << v;
    // Against the exact constant 2.9432752...; the brief's (and TimeStep's) 2.9432 is 2.6e-5 low.
    EXPECT_NEAR(r.duration_s / (kHertzDurationExact * th.delta_max_m / v), 1.0, 1e-5);
    EXPECT_NEAR(r.duration_s / th.duration_s, 1.0, 5e-5);
    EXPECT_NEAR(r.restitution, 1.0, 1e-7);
  }
}

TEST(ReferenceIntegrator, ScaleInvariantAndConverged) {
  for (bool tensile : {true, false})
    for (double e : kRestitutions) {
      const auto c = pv::wallContact(e, tensile);
      const double e_default = pv::integrateNormalImpact(c, 0.2, 5e4).restitution;
      const double e_fine = pv::integrateNormalImpact(c, 0.2, 1e5).restitution;
      // Halving the step moves e by < 1e-6: the reference is converged far below the engine's
      // O(dt) error (~1e-3 at 100 steps per contact).
      EXPECT_NEAR(e_fine, e_default, 1e-6) << "e = " << e << " tensile = " << tensile;
      for (double v : {0.05, 1.0}) {
        const double e_v = pv::integrateNormalImpact(c, v, 5e4).restitution;
        EXPECT_NEAR(e_v, e_default, 1e-7) << "v = " << v;  // scale invariance, round-off only
      }
      // Sphere-sphere: other R and m*, same dimensionless equation.
      const double e_pair = pv::integrateNormalImpact(pv::pairContact(e, tensile), 0.2, 5e4).restitution;
      EXPECT_NEAR(e_pair, e_default, 1e-7);
    }
}

// ---------------------------------------------------------------------------------------------
// Elastic impacts against Hertz theory.
// Tolerances at N steps per contact (half-period of the contact oscillation = N steps):
//  - delta_max: the peak is sampled at steps, error <= 1 - cos(pi/(2N)) ~ pi^2/(8N^2), plus the
//    O((pi/N)^2) velocity-Verlet error: allow pi^2/(4N^2) (1e-3 at N = 50, 2.5e-4 at N = 100);
//  - F_max ~ delta_max^(3/2): 1.5 times that;
//  - duration: entry and exit are interpolated linearly between steps; the exit step carries a
//    curvature error of the same order: same bound as delta_max;
//  - kinetic energy: velocity Verlet is symplectic, no secular drift; after the contact the
//    residue is the O(dt^2) shadow-energy offset at entry/exit: allow 1e-4 (50/N)^2; a spurious
//    damping of even 0.1% would fail it.
// The errors measured against these bounds: docs/validation.md, "What the tests measured".
// ---------------------------------------------------------------------------------------------

namespace {
void expectHertz(const pv::EngineImpact& r, const pv::HertzTheory& th, double n, const char* what, double v) {
  const double tol = std::numbers::pi * std::numbers::pi / (4.0 * n * n);
  SCOPED_TRACE(::testing::Message() << what << " v = " << v << " N = " << n);
  EXPECT_NEAR(r.delta_max_m / th.delta_max_m, 1.0, tol);
  EXPECT_NEAR(r.force_max_N / th.force_max_N, 1.0, 1.5 * tol);
  EXPECT_NEAR(r.duration_s / (kHertzDurationExact * th.delta_max_m / v), 1.0, tol);
  EXPECT_NEAR(r.ke_out / r.ke_in, 1.0, 1e-4 * (50.0 / n) * (50.0 / n));
  EXPECT_NEAR(r.restitution(), 1.0, 1e-4 * (50.0 / n) * (50.0 / n));
  // The contact really lasted about N steps (the step was chosen from the same theory).
  EXPECT_NEAR(static_cast<double>(r.contact_steps), n, 0.02 * n + 2);
}
}  // namespace

TEST(NormalImpactElastic, SphereWallMatchesHertz) {
  const auto m = pv::paperMaterial(1.0);
  for (double n : {50.0, 100.0})
    for (double v : kSpeeds) {
      const auto th = pv::hertzTheory(pv::effectiveModulus(), pv::kRadius, pv::sphereMass(), v);
      const auto r = pv::runWallImpact(m, true, v, 0.0, n);
      expectHertz(r, th, n, "sphere-wall", v);
      std::cout << "[hertz] wall v=" << v << " N=" << n
                << "  delta_max/theory-1 = " << r.delta_max_m / th.delta_max_m - 1
                << "  F_max/theory-1 = " << r.force_max_N / th.force_max_N - 1
                << "  t_c/theory-1 = " << r.duration_s / (kHertzDurationExact * th.delta_max_m / v) - 1
                << "  KE_out/KE_in-1 = " << r.ke_out / r.ke_in - 1 << "\n";
    }
}

TEST(NormalImpactElastic, SphereSphereMatchesHertzAndConserves) {
  const auto m = pv::paperMaterial(1.0);
  for (double n : {50.0, 100.0})
    for (double v : kSpeeds) {
      const auto th = pv::hertzTheory(pv::effectiveModulus(), 0.5 * pv::kRadius, 0.5 * pv::sphereMass(), v);
      const auto r = pv::runPairImpact(m, true, v, n);
      expectHertz(r, th, n, "sphere-sphere", v);
      // Momentum: the pair force is applied as +F / -F, so the total is conserved to round-off
      // (the initial total is zero; compare with the momentum of one sphere, m v / 2).
      EXPECT_NEAR(r.px_out - r.px_in, 0.0, 1e-12 * pv::sphereMass() * v);
      std::cout << "[hertz] pair v=" << v << " N=" << n
                << "  delta_max/theory-1 = " << r.delta_max_m / th.delta_max_m - 1
                << "  F_max/theory-1 = " << r.force_max_N / th.force_max_N - 1
                << "  t_c/theory-1 = " << r.duration_s / (kHertzDurationExact * th.delta_max_m / v) - 1
                << "  KE_out/KE_in-1 = " << r.ke_out / r.ke_in - 1
                << "  dp/(m v) = " << (r.px_out - r.px_in) / (pv::sphereMass() * v) << "\n";
    }
}

// ---------------------------------------------------------------------------------------------
// Damped impacts: realised restitution against the reference.
// Tolerance 3e-3 at 100 steps per contact: the engine's velocity Verlet evaluates the damping
// force with the half-step velocity v(n+1/2) at x(n+1), a lag of dt/2, and cuts the contact's
// start and end at whole steps; both are O(dt) errors in e, which shrink with the step (see
// ConvergesWithStep; the measured error: docs/validation.md, "What the tests measured").
// ---------------------------------------------------------------------------------------------

namespace {
constexpr double kRestitutionTol = 3e-3;

struct TableRow {
  double e_in;
  double e_ref;
  double e_wall[3];  // per speed
  double e_pair;     // 0.2 m/s
};

std::vector<TableRow> measureTable(bool tensile) {
  std::vector<TableRow> rows;
  for (double e : kRestitutions) {
    TableRow row{};
    row.e_in = e;
    row.e_ref = referenceRestitution(e, tensile);
    const auto m = pv::paperMaterial(e);
    for (int k = 0; k < 3; ++k)
      row.e_wall[k] = pv::runWallImpact(m, tensile, kSpeeds[k], 0.0, kStepsPerContact).restitution();
    row.e_pair = pv::runPairImpact(m, tensile, 0.2, kStepsPerContact).restitution();
    rows.push_back(row);
  }
  return rows;
}

void printTable(const char* setting, const std::vector<TableRow>& rows) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(4);
  os << "\nRealised restitution, model.tensile_normal_force = " << setting << " (engine at "
     << static_cast<int>(kStepsPerContact) << " steps per contact)\n"
     << "| e input | e realised (reference) | engine wall 0.05 m/s | 0.2 m/s | 1 m/s |"
        " engine pair 0.2 m/s |\n"
     << "|---|---|---|---|---|---|\n";
  for (const auto& r : rows)
    os << "| " << r.e_in << " | " << r.e_ref << " | " << r.e_wall[0] << " | " << r.e_wall[1] << " | " << r.e_wall[2]
       << " | " << r.e_pair << " |\n";
  std::cout << os.str();
}
}  // namespace

TEST(NormalImpactDamped, RestitutionAgainstReferenceBothSettings) {
  for (bool tensile : {true, false}) {
    const auto rows = measureTable(tensile);
    printTable(tensile ? "true (default)" : "false (clamped F_N >= 0)", rows);
    for (const auto& r : rows) {
      SCOPED_TRACE(::testing::Message() << "e = " << r.e_in << " tensile = " << tensile);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.e_wall[k], r.e_ref, kRestitutionTol) << "v = " << kSpeeds[k];
      EXPECT_NEAR(r.e_pair, r.e_ref, kRestitutionTol);
      // Velocity independence at fixed steps per contact: the discrete dynamics are exactly
      // scale invariant too (dt ~ t_c(v), start gap ~ v dt), so the three speeds agree to
      // round-off; a velocity-dependent term in the law would break this.
      const double lo = *std::min_element(r.e_wall, r.e_wall + 3);
      const double hi = *std::max_element(r.e_wall, r.e_wall + 3);
      EXPECT_LT(hi - lo, 1e-9);
      // Sphere-sphere and sphere-wall: the same dimensionless equation (round-off).
      EXPECT_NEAR(r.e_pair, r.e_wall[1], 1e-9);
      RecordProperty(std::string(tensile ? "tensile" : "clamped") + "_e" +
                         std::to_string(static_cast<int>(std::lround(10 * r.e_in))) + "_realised",
                     std::to_string(r.e_ref));
    }
  }
}

TEST(NormalImpactDamped, VelocityIndependentAtFixedStep) {
  // The physical statement: one fixed dt (100 steps per contact at the fastest impact, 1 m/s),
  // so slower impacts get more steps (t_c ~ v^(-1/5): 182 steps at 0.05 m/s). e_realised must
  // not depend on the speed beyond the O(dt) discretisation error, 3e-3 as above.
  const double dt_steps_fast = kStepsPerContact;
  for (bool tensile : {true, false})
    for (double e : kRestitutions) {
      const auto m = pv::paperMaterial(e);
      const double e_ref = referenceRestitution(e, tensile);
      double lo = 1e9, hi = -1e9;
      for (double v : kSpeeds) {
        const double n = dt_steps_fast * std::pow(v, -0.2);  // same dt for every speed
        const double er = pv::runWallImpact(m, tensile, v, 0.0, n).restitution();
        EXPECT_NEAR(er, e_ref, kRestitutionTol) << "e = " << e << " v = " << v;
        lo = std::min(lo, er);
        hi = std::max(hi, er);
      }
      EXPECT_LT(hi - lo, kRestitutionTol) << "e = " << e << " tensile = " << tensile;
    }
}

TEST(NormalImpactDamped, ConvergesWithStep) {
  // The engine-reference difference is discretisation, not a different law: it shrinks with dt.
  // e = 0.3, where the damping (and so the error) is largest; 4x the steps must cut the error
  // by more than 2x (first order gives 4x; measured: docs/validation.md).
  for (bool tensile : {true, false}) {
    const auto m = pv::paperMaterial(0.3);
    const double e_ref = referenceRestitution(0.3, tensile);
    const double err100 = std::abs(pv::runWallImpact(m, tensile, 0.2, 0.0, 100).restitution() - e_ref);
    const double err400 = std::abs(pv::runWallImpact(m, tensile, 0.2, 0.0, 400).restitution() - e_ref);
    EXPECT_LT(err400, 0.5 * err100) << "tensile = " << tensile;
    EXPECT_LT(err400, 1e-3) << "tensile = " << tensile;
  }
}

TEST(NormalImpactDamped, TensileDefaultRealisesInputRestitution) {
  // The default is tensile (the formula as it stands).
  EXPECT_TRUE(eng::contact::ModelSwitches{}.tensile_normal_force);
  // The reference: with F_N allowed to pull, the paper's beta and 2 sqrt(5/6) prefactor give
  // e_realised = e_input to the reference's accuracy (|difference| < 1e-6 over e = 0.05..0.95),
  // i.e. the beta(e) relation is exact for this damped Hertz law.
  for (double e : {0.05, 0.1, 0.3, 0.5, 0.6, 0.75, 0.9, 0.95})
    EXPECT_NEAR(pv::integrateNormalImpact(pv::wallContact(e, true), 0.2).restitution, e, 1e-6) << "e = " << e;
  // The engine at 100 steps per contact: within the O(dt) tolerance of the input e.
  for (double e : kRestitutions)
    EXPECT_NEAR(pv::runWallImpact(pv::paperMaterial(e), true, 0.2, 0.0, kStepsPerContact).restitution(), e,
                kRestitutionTol);
  // Clamped at F_N >= 0 the rebound is livelier: about 0.40 / 0.63 / 0.90 (docs/validation.md,
  // the table of realised restitution).
  const double quoted[] = {0.40, 0.63, 0.90};
  for (int k = 0; k < 3; ++k) {
    const double er = referenceRestitution(kRestitutions[k], false);
    EXPECT_GT(er, kRestitutions[k]);
    EXPECT_NEAR(er, quoted[k], 0.005) << "e = " << kRestitutions[k];
  }
}
