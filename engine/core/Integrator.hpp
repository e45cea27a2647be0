#pragma once
/// @file Integrator.hpp
/// Velocity Verlet for spheres (paper Eq. B1): v += (F/m + g) dt/2 and w += T/I dt/2 around the
/// drift x += v dt. Spheres need no orientation, only the angular velocity (I = 2/5 m r^2).
#include "engine/core/ParticleStore.hpp"

namespace poreflow::engine {

/// Half kick of particle i by the stored contact force and torque plus gravity. Returns the sum
/// of the new velocity and spin components (a tree, from registers: the caller's test for a
/// non-finite state then waits on no store and no chain of additions).
inline double halfKick(ParticleStore& p, std::size_t i, const Vec3& gravity_m_per_s2, double half_dt_s) {
  const double im = p.inv_mass[i], ii = p.inv_inertia[i];
  const double vx = p.vx[i] + (p.fx[i] * im + gravity_m_per_s2.x()) * half_dt_s;
  const double vy = p.vy[i] + (p.fy[i] * im + gravity_m_per_s2.y()) * half_dt_s;
  const double vz = p.vz[i] + (p.fz[i] * im + gravity_m_per_s2.z()) * half_dt_s;
  const double wx = p.wx[i] + p.tx[i] * ii * half_dt_s;
  const double wy = p.wy[i] + p.ty[i] * ii * half_dt_s;
  const double wz = p.wz[i] + p.tz[i] * ii * half_dt_s;
  p.vx[i] = vx;
  p.vy[i] = vy;
  p.vz[i] = vz;
  p.wx[i] = wx;
  p.wy[i] = wy;
  p.wz[i] = wz;
  return ((vx + vy) + (vz + wx)) + (wy + wz);
}

}  // namespace poreflow::engine
