#pragma once
/// @file RollingCdt.hpp
/// Constant directional torque rolling resistance, M_R = -mu_r |F_N| R xi_R (Eq. B2d).
#include <cmath>

#include "engine/Types.hpp"

namespace poreflow::engine::contact {

/// Rolling torque on i (j receives the opposite).
///
/// xi_R is the unit relative angular velocity omega_i - omega_j. The constant-torque model is
/// discontinuous at zero relative rotation: applied at full strength to a contact at rest it
/// reverses the spin every step (chatter). The guard caps |M_R| at the torque that brings the
/// relative rotation to rest within one step, I* |omega*| / dt with 1/I* = 1/I_i + 1/I_j, where
/// omega* is the relative angular velocity this step would reach under this contact's own
/// tangential torque. A contact that can hold (|M| needed <= mu_r |F_N| R) then holds exactly;
/// in full rolling the model is the paper's.
///
/// @param predicted_relative_omega omega* [rad/s]
/// @param effective_inertia_kg_m2 I*
inline Vec3 rollingTorqueCdt(double rolling_friction, double normal_force_abs_N,
                             double reduced_radius_m, const Vec3& predicted_relative_omega,
                             double effective_inertia_kg_m2, double dt_s) {
  const double w = predicted_relative_omega.norm();
  if (w == 0.0) return Vec3::Zero();
  double magnitude = rolling_friction * normal_force_abs_N * reduced_radius_m;
  const double stop_in_one_step = effective_inertia_kg_m2 * w / dt_s;
  if (magnitude > stop_in_one_step) magnitude = stop_in_one_step;
  return (-magnitude / w) * predicted_relative_omega;
}

}  // namespace poreflow::engine::contact
