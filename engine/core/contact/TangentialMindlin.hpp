#pragma once
/// @file TangentialMindlin.hpp
/// Mindlin tangential spring with history, its dashpot, and the Coulomb cap (Eq. B2c).
#include <cmath>

#include "engine/core/Types.hpp"
#include "engine/core/contact/NormalHertz.hpp"

namespace poreflow::engine::contact {

/// Advances the tangential spring elongation delta_T (the contact history) by one step and
/// returns the tangential force on i.
///
/// delta_T is first projected onto the current tangent plane (as docs/engine.md's contact law
/// and LIGGGHTS do; a normal turning by theta per step shortens it by theta^2/2, a loss that
/// vanishes as dt -> 0),
/// then integrated with the tangential contact-point velocity: delta_T += v_t dt. The force is F_S = -k_T delta_T +
/// eta_T v_t with k_T = 8 G* sqrt(R delta_n) and eta_T = -2 sqrt(5/6) beta sqrt(k_T m*). When |F_S| exceeds Coulomb
/// (Eq. B2c, F_S = min[k_T delta_T + eta_T v_t, mu_s F_N]): when the spring alone exceeds mu_s |F_N| the contact slides
/// and delta_T is scaled back so that |k_T delta_T| = mu_s |F_N|; the total, spring plus dashpot, is then capped at
/// mu_s |F_N| too. The spring alone decides sliding: resetting delta_T to make spring plus dashpot equal the cap (as a
/// literal reading would) stores, at the onset of a sliding contact where F_N is nearly all damping, an elongation ~
/// dt^(-1/4) along the slip, and the rebound then depends on dt without converging
/// (tests/validation/test_oblique_impact.cpp, PartialSlipOnsetConvergesWithStep).
///
/// @param effective_shear_Pa G*
/// @param sqrt_r_delta_m sqrt(R delta_n) from hertzNormal
/// @param eta_t eta_T = -2 sqrt(5/6) beta sqrt(k_T m*) [kg/s], 0 with the dashpot off
/// @param tangential_velocity v_t [m/s], the contact-point relative velocity less its normal part
/// @param normal unit normal n_ij (from j to i)
/// @param coulomb_limit_N mu_s |F_N|
/// @param cap_total whether the cap bounds spring plus dashpot (the paper); false (LIGGGHTS): a
///        sliding contact's force is the capped spring alone, a sticking one's is not capped
/// @param history delta_T [m], in and out
inline Vec3 mindlinTangential(double effective_shear_Pa, double sqrt_r_delta_m, double eta_t,
                              const Vec3& tangential_velocity, const Vec3& normal, double dt_s, double coulomb_limit_N,
                              bool cap_total, Vec3& history) {
  history -= history.dot(normal) * normal;
  history += tangential_velocity * dt_s;

  const double k_t = 8.0 * effective_shear_Pa * sqrt_r_delta_m;
  const double cap2 = coulomb_limit_N * coulomb_limit_N;
  Vec3 spring = -k_t * history;
  const double s2 = spring.squaredNorm();
  if (s2 > cap2) {
    const double scale = coulomb_limit_N / std::sqrt(s2);
    history *= scale;
    spring *= scale;
    if (!cap_total) return spring;
  }
  Vec3 force = spring + eta_t * tangential_velocity;
  const double f2 = force.squaredNorm();
  if (cap_total && f2 > cap2) force *= coulomb_limit_N / std::sqrt(f2);
  return force;
}

}  // namespace poreflow::engine::contact
