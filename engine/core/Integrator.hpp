#pragma once
/// @file Integrator.hpp
/// Velocity Verlet for spheres (paper Eq. B1): v += (F/m + g) dt/2 and w += T/I dt/2 around the
/// drift x += v dt. Spheres need no orientation, only the angular velocity (I = 2/5 m r^2).
/// Both sweeps are vectorised on the process's SimdPath, with the same bits on every path.
#include <cstddef>

#include "engine/core/ParticleStore.hpp"

namespace poreflow::engine {

/// Opening half kick and drift of particles [b, e) by the stored contact force and torque plus
/// gravity. Returns the largest squared displacement of the range from the list's reference
/// positions (rx, ry, rz).
double driftRange(ParticleStore& p, const double* rx, const double* ry, const double* rz, const Vec3& gravity_m_per_s2,
                  double dt_s, std::size_t b, std::size_t e);

/// Closing half kick of particles [b, e). Returns the first of them whose new velocity or spin
/// has a non-finite component (or whose components' sum overflows: a blow-up too), else e.
std::size_t kickRange(ParticleStore& p, const Vec3& gravity_m_per_s2, double half_dt_s, std::size_t b, std::size_t e);

}  // namespace poreflow::engine
