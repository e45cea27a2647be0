// Analytic checks of the pure contact-law functions (engine/core/contact/).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/Material.hpp"
#include "engine/core/contact/ContactLaw.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::contact;

namespace {
constexpr double kE = 5.494505494505494e6;  // E* of two paper spheres, 1e7 / (2 * 0.91)
constexpr double kR = 7.5e-5;               // R of two 0.3 mm spheres
constexpr double kM = 1.4137e-8;            // m* of two 0.3 mm spheres of rho 2000
}  // namespace

TEST(HertzNormal, ElasticForceIsHertz) {
  const double delta = 2e-6;
  const NormalForce f = hertzNormal(kE, 0.0, kR, kM, delta, 0.0, true);
  EXPECT_NEAR(f.elastic, 4.0 / 3.0 * kE * std::sqrt(kR) * std::pow(delta, 1.5), 1e-18);
  EXPECT_EQ(f.damping, 0.0);
  EXPECT_EQ(f.total, f.elastic);
  EXPECT_NEAR(f.sqrt_r_delta, std::sqrt(kR * delta), 1e-20);
}

TEST(HertzNormal, DampingOpposesApproachAndFollowsEqB4) {
  const double beta = dampingRatioFromRestitution(0.6), delta = 1e-6, vn = -0.1;
  const NormalForce f = hertzNormal(kE, beta, kR, kM, delta, vn, true);
  const double kn = 2 * kE * std::sqrt(kR * delta);
  const double eta = -2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(kn * kM);
  EXPECT_NEAR(f.damping, eta * vn, 1e-15);
  EXPECT_GT(f.damping, 0.0);  // approaching: repulsive
  const NormalForce sep = hertzNormal(kE, beta, kR, kM, delta, +0.1, true);
  EXPECT_LT(sep.damping, 0.0);  // separating: the dashpot pulls
}

TEST(HertzNormal, ClampingRemovesTensileForce) {
  const double beta = dampingRatioFromRestitution(0.3);
  // Tiny overlap, fast separation: elastic part small, damping pulls.
  const NormalForce free = hertzNormal(kE, beta, kR, kM, 1e-9, 0.5, true);
  const NormalForce clamped = hertzNormal(kE, beta, kR, kM, 1e-9, 0.5, false);
  EXPECT_LT(free.total, 0.0);
  EXPECT_EQ(clamped.total, 0.0);
}

TEST(MindlinTangential, ElasticBelowCoulombLimit) {
  Vec3 h = Vec3::Zero();
  const Vec3 n = Vec3::UnitZ();
  const Vec3 vt(1e-3, 0, 0);
  const double dt = 1e-6, g = 3e6, srd = 1e-5;
  const Vec3 f = mindlinTangential(g, srd, 0.0, vt, n, dt, 1.0, true, h);
  EXPECT_NEAR(h.x(), 1e-9, 1e-24);
  EXPECT_NEAR(f.x(), -8 * g * srd * 1e-9, 1e-18);
  EXPECT_EQ(f.y(), 0.0);
}

TEST(MindlinTangential, CoulombCapResetsSpring) {
  Vec3 h(1e-6, 0, 0);  // a large stored elongation
  const Vec3 n = Vec3::UnitZ();
  const Vec3 vt(1e-2, 0, 0);
  const double g = 3e6, srd = 1e-5, beta = dampingRatioFromRestitution(0.6), cap = 1e-6;
  const double eta = -2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(8 * g * srd * kM);
  const Vec3 f = mindlinTangential(g, srd, eta, vt, n, 1e-7, cap, true, h);
  EXPECT_NEAR(f.norm(), cap, 1e-18);
  EXPECT_LT(f.x(), 0.0);
  // The spring alone exceeded the cap: it is scaled back to carry exactly the cap.
  const double kt = 8 * g * srd;
  EXPECT_NEAR((kt * h).norm(), cap, 1e-18);
  EXPECT_GT(h.x(), 0.0);
}

TEST(MindlinTangential, DashpotAloneAboveCapDoesNotResetSpring) {
  // At contact onset the dashpot can exceed mu_s |F_N| while the spring is tiny: the total is
  // capped, but the spring keeps its elongation (no sliding reset).
  Vec3 h = Vec3::Zero();
  const Vec3 n = Vec3::UnitZ();
  const Vec3 vt(0.1, 0, 0);
  const double g = 3e6, srd = 1e-6, beta = dampingRatioFromRestitution(0.6), dt = 1e-8;
  const double kt = 8 * g * srd;
  const double eta = -2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(kt * kM);
  const double cap = 0.5 * std::abs(eta) * 0.1;
  const Vec3 f = mindlinTangential(g, srd, eta, vt, n, dt, cap, true, h);
  EXPECT_NEAR(f.norm(), cap, 1e-15 * cap);
  EXPECT_NEAR(h.x(), 0.1 * dt, 1e-22);
}

// model.coulomb_cap = "spring" (LIGGGHTS): a sliding contact's force is the spring scaled to the
// cap with no dashpot; a sticking one keeps spring plus dashpot even above the cap.
TEST(MindlinTangential, SpringCapSlidesWithoutTheDashpotAndSticksUncapped) {
  const Vec3 n = Vec3::UnitZ();
  const double g = 3e6, srd = 1e-5, beta = dampingRatioFromRestitution(0.6);
  const double kt = 8 * g * srd;
  const double eta = -2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(kt * kM);
  {  // sliding: the force is exactly -cap along the spring, whatever the dashpot would add
    Vec3 h(1e-6, 0, 0);
    const double cap = 1e-6;
    const Vec3 f = mindlinTangential(g, srd, eta, Vec3(1e-2, 0, 0), n, 1e-7, cap, false, h);
    EXPECT_NEAR(f.x(), -cap, 1e-18);
    EXPECT_NEAR((kt * h).norm(), cap, 1e-18);
  }
  {  // sticking with a dashpot above the cap: not capped, -k_T delta_T + eta_T v_t exactly
    Vec3 h = Vec3::Zero();
    const double dt = 1e-8, v = 0.1, cap = 0.5 * std::abs(eta) * v;
    const Vec3 f = mindlinTangential(g, 1e-5, eta, Vec3(v, 0, 0), n, dt, cap, false, h);
    EXPECT_NEAR(f.x(), -kt * v * dt + eta * v, 1e-12 * std::abs(eta * v));
    EXPECT_GT(f.norm(), 1.9 * cap);  // the paper's law would give exactly cap
  }
}

TEST(MindlinTangential, HistoryIsProjectedOntoTangentPlane) {
  Vec3 h(1e-8, 0, 0);
  const Vec3 n = Vec3(1, 0, 1).normalized();  // the normal has turned by 45 degrees
  mindlinTangential(3e6, 1e-5, 0.0, Vec3::Zero(), n, 1e-6, 1.0, true, h);
  EXPECT_NEAR(h.dot(n), 0.0, 1e-22);
  EXPECT_NEAR(h.norm(), 1e-8 * std::sqrt(0.5), 1e-20);  // the projection of (1e-8, 0, 0)
}

TEST(RollingCdt, FullTorqueWhileRolling) {
  const Vec3 w(0, 100.0, 0);
  const double inertia = 1e-15, dt = 1e-6;
  const Vec3 m = rollingTorqueCdt(0.3 * 1e-6 * kR, w, inertia / dt);
  // I w / dt = 1e-7 exceeds mu_r F R = 2.25e-11, so the paper's torque applies.
  EXPECT_NEAR(m.y(), -0.3 * 1e-6 * kR, 1e-20);
  EXPECT_EQ(m.x(), 0.0);
}

TEST(RollingCdt, GuardStopsRotationWithoutReversingIt) {
  const Vec3 w(0, 1e-6, 0);
  const double inertia = 1e-15, dt = 1e-6;
  const Vec3 m = rollingTorqueCdt(0.3 * 1e-6 * kR, w, inertia / dt);
  // Capped at I w / dt: one step of this torque brings w to exactly zero, not beyond.
  EXPECT_NEAR(m.y(), -inertia * 1e-6 / dt, 1e-30);
  EXPECT_NEAR(w.y() + m.y() * dt / inertia, 0.0, 1e-18);
  EXPECT_EQ(rollingTorqueCdt(0.3 * 1e-6 * kR, Vec3::Zero(), inertia / dt), Vec3::Zero());
}

TEST(ContactLaw, TangentialDampingFromNormalDampingFollowsEqB4) {
  // eta_T = -2 sqrt(5/6) beta sqrt(k_T m*) with k_T = 8 G* sqrt(R delta): the pair table's factor
  // times eta_N must give it.
  Material m;
  const PairProperties pp = mixMaterials(m, m);
  const double delta = 1e-6;
  const NormalForce fn = hertzNormal(pp.effective_modulus_Pa, pp.damping_ratio, kR, kM, delta, 0.0, true);
  const double kt = 8 * pp.effective_shear_Pa * std::sqrt(kR * delta);
  const double eta_t = -2 * std::sqrt(5.0 / 6.0) * pp.damping_ratio * std::sqrt(kt * kM);
  EXPECT_NEAR(fn.eta_n * pp.tangential_damping_factor, eta_t, 1e-12 * std::abs(eta_t));
}

TEST(ContactLaw, ActionEqualsReactionAndTorqueBalance) {
  // Two spheres sliding past each other: F on j is -F on i, and the total angular momentum
  // change about the contact point is zero (torques equal lever x force, rolling cancels).
  Material mat;
  const PairProperties pp = mixMaterials(mat, mat);
  ContactPoint c;
  c.normal = Vec3(0.2, 0.1, 1).normalized();
  c.overlap_m = 1e-6;
  c.reduced_radius_m = kR;
  c.effective_mass_kg = kM;
  c.lever_i_m = 1.5e-4 - 0.5e-6;
  c.lever_j_m = 1.5e-4 - 0.5e-6;
  c.velocity_i = Vec3(0.01, -0.02, -0.03);
  c.velocity_j = Vec3(-0.01, 0.0, 0.01);
  c.omega_i = Vec3(5, 0, -3);
  c.omega_j = Vec3(0, 2, 1);
  Vec3 h = Vec3::Zero();
  const ModelSwitches sw;
  const ContactResult r = evaluateContact(pp, sw, c, 1e-6, h);
  // Total torque about the origin: x_i x F + T_i + x_j x (-F) + T_j = 0 with x_i - x_j = d n.
  const double d = c.lever_i_m + c.lever_j_m;
  const Vec3 total = (d * c.normal).cross(r.force_i) + r.torque_i + r.torque_j;
  EXPECT_NEAR(total.norm(), 0.0, 1e-12 * r.force_i.norm() * d);
  EXPECT_GT(r.force_i.dot(c.normal), 0.0);  // approaching: repulsive
}

// model.rolling_normal_force: the |F_N| the rolling torque multiplies. While the spheres approach
// the dashpot adds to the elastic force, and "elastic" (LIGGGHTS's cdt) leaves it out.
TEST(EvaluateContact, TheRollingTorquesNormalForceIsTheTotalOrTheElasticPart) {
  Material m;
  m.restitution = 0.6;
  const PairProperties pp = mixMaterials(m, m);
  ContactPoint c;
  c.normal = Vec3::UnitZ();
  c.overlap_m = 1e-6;
  c.reduced_radius_m = kR;
  c.effective_mass_kg = kM;
  c.lever_i_m = c.lever_j_m = 1.5e-4;
  c.velocity_i = Vec3(0, 0, -0.1);  // approaching
  c.velocity_j = Vec3::Zero();
  c.omega_i = c.omega_j = Vec3::Zero();
  const NormalForce fn = hertzNormal(pp.effective_modulus_Pa, pp.damping_ratio, kR, kM, 1e-6, -0.1, true);
  ASSERT_GT(fn.damping, 0.1 * fn.elastic);
  for (const auto choice : {ModelSwitches::RollingNormalForce::Total, ModelSwitches::RollingNormalForce::Elastic}) {
    ModelSwitches sw;
    sw.rolling_normal_force = choice;
    Vec3 h = Vec3::Zero();
    const ContactResult r = evaluateContact(pp, sw, c, 1e-7, h);
    EXPECT_EQ(r.normal_force_N, fn.total);
    EXPECT_EQ(r.rolling_normal_force_N, choice == ModelSwitches::RollingNormalForce::Total ? fn.total : fn.elastic);
  }
}
