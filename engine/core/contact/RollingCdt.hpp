#pragma once
/// @file RollingCdt.hpp
/// Constant directional torque rolling resistance, M_R = -mu_r |F_N| R xi_R (Eq. B2d).
#include <cmath>
#include <limits>

#include "engine/core/Types.hpp"

namespace poreflow::engine::contact {

/// The stop gain that switches the guard off (model.rolling_guard = false): the full torque
/// whenever the spin is not zero.
inline constexpr double kNoGuard = std::numeric_limits<double>::infinity();

/// Rolling torque on i (j receives the opposite), M_R = -mu_r |F_N| R xi_R.
///
/// xi_R is the unit relative angular velocity omega_i - omega_j. The constant-torque model is
/// discontinuous at zero relative rotation: applied at full strength to a contact at rest it
/// reverses the spin every step (chatter). The guard caps |M_R| at the torque that brings the
/// relative rotation to rest within one step, I_stop |omega*| / dt. omega* is the relative
/// angular velocity this step would reach under all the other torques on both particles (the
/// tangential torques of every contact), and I_stop is this contact's share of the pair's
/// effective inertia (1/I_i + 1/I_j)^-1: its rolling capacity mu_r |F_N| R over the larger of
/// the two particles' summed capacities. The contacts of one particle then together stop its
/// rotation exactly whenever their summed capacity suffices (a static packing holds), without
/// overshooting; in full rolling the torque is the paper's. (A guard that saw only its own
/// contact's tangential torque left spurious torques in static packings, where tangential
/// torques cancel between contacts, and a settled bed crept.)
///
/// @param max_torque_Nm mu_r |F_N| R [N m], R the reduced radius (a wall: the sphere's radius)
/// @param predicted_relative_omega omega* [rad/s]
/// @param stop_gain_Nms I_stop / dt [N m s]: the torque per unit of relative spin that stops it
///        within one step
inline Vec3 rollingTorqueCdt(double max_torque_Nm, const Vec3& predicted_relative_omega, double stop_gain_Nms) {
  const double w2 = predicted_relative_omega.squaredNorm();
  if (w2 == 0.0) return Vec3::Zero();
  // Guarded (the stopping torque k |omega*| is below the capacity): M = -k omega*, no sqrt.
  if (max_torque_Nm * max_torque_Nm > stop_gain_Nms * stop_gain_Nms * w2)
    return -stop_gain_Nms * predicted_relative_omega;
  return (-max_torque_Nm / std::sqrt(w2)) * predicted_relative_omega;
}

}  // namespace poreflow::engine::contact
