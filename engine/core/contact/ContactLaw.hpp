#pragma once
/// @file ContactLaw.hpp
/// The paper's contact law composed from its role slots (normal with damping, tangential; the
/// rolling slot is RollingCdt.hpp), evaluated for one contact. Used unchanged for
/// particle-particle and particle-wall contacts.
#include "engine/core/Material.hpp"
#include "engine/core/Types.hpp"
#include "engine/core/contact/ModelSwitches.hpp"
#include "engine/core/contact/NormalHertz.hpp"
#include "engine/core/contact/RollingCdt.hpp"
#include "engine/core/contact/TangentialMindlin.hpp"

namespace poreflow::engine::contact {

/// Geometry and kinematics of one contact of i with j (j a particle or a wall).
struct ContactPoint {
  Vec3 normal;                  ///< n_ij, unit, from j to i
  double overlap_m;             ///< delta_n > 0
  double reduced_radius_m;      ///< R
  double effective_mass_kg;     ///< m*
  double lever_i_m;             ///< distance from i's centre to the contact point
  double lever_j_m;             ///< same for j (0 for a wall)
  Vec3 velocity_i, velocity_j;  ///< [m/s]; velocity_j of a wall is its prescribed velocity
  Vec3 omega_i, omega_j;        ///< [rad/s]; zero for a wall
};

/// Result of one contact's normal and tangential laws: force on i (j gets -force_i), and the
/// tangential force's torques on i and on j. The rolling torque is applied afterwards, from the
/// particles' predicted spins (Simulation::computeForces, RollingCdt.hpp), because its guard
/// needs every contact's tangential torque on both particles.
struct ContactResult {
  Vec3 force_i;
  Vec3 torque_i;
  Vec3 torque_j;
  double normal_force_N;          ///< F_N (signed)
  double rolling_normal_force_N;  ///< the |F| of the rolling torque mu_r |F| R (ModelSwitches)
};

// Forced inline: it sits in the hot pair loop, and inlining lets the compiler drop the
// ContactPoint copy (what that saves: docs/benchmarks.md, "Measured and kept").
[[gnu::always_inline]] inline ContactResult evaluateContact(const PairProperties& pp, const ModelSwitches& sw,
                                                            const ContactPoint& c, double dt_s, Vec3& history) {
  const Vec3& n = c.normal;
  const Vec3 v_rel = c.velocity_i - c.velocity_j - (c.lever_i_m * c.omega_i + c.lever_j_m * c.omega_j).cross(n);
  const double vn = v_rel.dot(n);
  const Vec3 vt = v_rel - vn * n;

  const NormalForce fn = hertzNormal(pp.effective_modulus_Pa, pp.damping_ratio, c.reduced_radius_m, c.effective_mass_kg,
                                     c.overlap_m, vn, sw.tensile_normal_force);
  const double fn_abs = std::abs(fn.total);
  // eta_T from eta_N: sqrt(k_T m*) = sqrt(k_n m*) sqrt(k_T/k_n), one square root less.
  const double eta_t = sw.tangential_dashpot ? fn.eta_n * pp.tangential_damping_factor : 0.0;
  const Vec3 ft =
      mindlinTangential(pp.effective_shear_Pa, fn.sqrt_r_delta, eta_t, vt, n, dt_s, pp.sliding_friction * fn_abs,
                        sw.coulomb_cap == ModelSwitches::CoulombCap::Total, history);
  const Vec3 n_cross_ft = n.cross(ft);

  ContactResult r;
  r.force_i = fn.total * n + ft;
  r.normal_force_N = fn.total;
  r.rolling_normal_force_N =
      sw.rolling_normal_force == ModelSwitches::RollingNormalForce::Total ? fn_abs : std::abs(fn.elastic);
  r.torque_i = -c.lever_i_m * n_cross_ft;
  r.torque_j = -c.lever_j_m * n_cross_ft;
  return r;
}

}  // namespace poreflow::engine::contact
