#pragma once
/// @file NormalHertz.hpp
/// Hertz elastic normal force with the paper's viscous damping (Appendix B, Eqs. B2a, B2b, B4).
/// A pure function: inputs in, result out, no state.
#include <cmath>

namespace poreflow::engine::contact {

/// sqrt(5/6) * 2, the prefactor of Eq. B4.
inline constexpr double kDampingPrefactor = 1.8257418583505538;

/// Normal force of one contact.
struct NormalForce {
  double elastic;       ///< F_NE = 4/3 E* sqrt(R) delta_n^(3/2) [N]            (Eq. B2a)
  double damping;       ///< F_ND = eta_N (v_ij . n_ij) [N], eta_N <= 0          (Eq. B2b, B4)
  double total;         ///< F_N = F_NE + F_ND [N]; clamped at 0 when tensile is not allowed
  double sqrt_r_delta;  ///< sqrt(R delta_n) [m], reused by the tangential law
  double eta_n;         ///< eta_N [kg/s], Eq. B4
};

/// @param effective_modulus_Pa E* (Eq. B3a)
/// @param damping_ratio beta = -ln e / sqrt(ln^2 e + pi^2)
/// @param reduced_radius_m R (Eq. B3b); a wall or a flat surface contributes 1/r = 0
/// @param effective_mass_kg m* = (1/m_i + 1/m_j)^-1; a wall contributes 1/m = 0
/// @param overlap_m delta_n > 0
/// @param normal_velocity_m_per_s v_ij . n_ij, negative while approaching
/// @param allow_tensile whether F_N may become negative (pulling) near the end of a contact
inline NormalForce hertzNormal(double effective_modulus_Pa, double damping_ratio, double reduced_radius_m,
                               double effective_mass_kg, double overlap_m, double normal_velocity_m_per_s,
                               bool allow_tensile) {
  const double sqrt_rd = std::sqrt(reduced_radius_m * overlap_m);
  const double k_n = 2.0 * effective_modulus_Pa * sqrt_rd;  // k_n = 2 E* sqrt(R delta_n)
  const double elastic = (2.0 / 3.0) * k_n * overlap_m;     // = 4/3 E* sqrt(R) delta^(3/2)
  const double eta_n = -kDampingPrefactor * damping_ratio * std::sqrt(k_n * effective_mass_kg);
  const double damping = eta_n * normal_velocity_m_per_s;
  double total = elastic + damping;
  if (!allow_tensile && total < 0.0) total = 0.0;
  return NormalForce{elastic, damping, total, sqrt_rd, eta_n};
}

}  // namespace poreflow::engine::contact
