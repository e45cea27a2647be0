#pragma once
/// @file Integrator.hpp
/// Velocity Verlet for spheres (paper Eq. B1): v += (F/m + g) dt/2 and w += T/I dt/2 around the
/// drift x += v dt. Spheres need no orientation, only the angular velocity (I = 2/5 m r^2).
#include "engine/core/ParticleStore.hpp"

namespace poreflow::engine {

/// Half kick of particle i by the stored contact force and torque plus gravity.
inline void halfKick(ParticleStore& p, std::size_t i, const Vec3& gravity_m_per_s2, double half_dt_s) {
  const double im = p.inv_mass[i], ii = p.inv_inertia[i];
  p.vx[i] += (p.fx[i] * im + gravity_m_per_s2.x()) * half_dt_s;
  p.vy[i] += (p.fy[i] * im + gravity_m_per_s2.y()) * half_dt_s;
  p.vz[i] += (p.fz[i] * im + gravity_m_per_s2.z()) * half_dt_s;
  p.wx[i] += p.tx[i] * ii * half_dt_s;
  p.wy[i] += p.ty[i] * ii * half_dt_s;
  p.wz[i] += p.tz[i] * ii * half_dt_s;
}

}  // namespace poreflow::engine
