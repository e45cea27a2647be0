#pragma once
/// @file ParticleStore.hpp
/// The particles' state in structure-of-arrays form: one contiguous array per component, so
/// that the force and integration loops stream through memory.
#include <vector>

#include "engine/core/Types.hpp"

namespace poreflow::engine {

class ParticleStore {
 public:
  std::size_t size() const { return id.size(); }

  /// Appends a sphere. Mass and inertia follow from the radius and the density:
  /// m = rho 4/3 pi r^3, I = 2/5 m r^2.
  ParticleIndex add(ParticleId pid, const Vec3& position_m, const Vec3& velocity_m_per_s, const Vec3& omega_rad_per_s,
                    double radius_m, double density_kg_m3, MaterialIndex mat);

  /// Sets particle i's radius, with the mass and moment of inertia of a sphere of density rho:
  /// those add() would give it.
  void setRadius(ParticleIndex i, double r, double rho);

  /// Reorders every array so that new index k holds old index order[k].
  void permute(const std::vector<ParticleIndex>& order);

  /// Keeps only the particles with keep[i] true, preserving their order.
  void compact(const std::vector<char>& keep);

  Vec3 position(ParticleIndex i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(ParticleIndex i) const { return {vx[i], vy[i], vz[i]}; }
  Vec3 omega(ParticleIndex i) const { return {wx[i], wy[i], wz[i]}; }
  Vec3 force(ParticleIndex i) const { return {fx[i], fy[i], fz[i]}; }
  Vec3 torque(ParticleIndex i) const { return {tx[i], ty[i], tz[i]}; }

  // Components, SI units. f and t hold the contact force [N] and torque [N m] of the last
  // force evaluation (gravity is added by the integrator, not stored here).
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  std::vector<ParticleId> id;
  std::vector<MaterialIndex> material;

  /// f(array) for every per-particle array, in a fixed order (the checkpoint's).
  template <class F>
  void forEachArray(F&& f) {
    for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &mass, &inv_mass,
                    &inv_inertia})
      f(*a);
    f(id);
    f(material);
  }
};

}  // namespace poreflow::engine
