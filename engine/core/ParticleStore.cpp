#include "engine/core/ParticleStore.hpp"
#include "engine/core/Constants.hpp"

#include <numbers>

namespace poreflow::engine {

ParticleIndex ParticleStore::add(ParticleId pid, const Vec3& p, const Vec3& v, const Vec3& w, double r, double rho,
                                 MaterialIndex mat) {
  const auto index = static_cast<ParticleIndex>(size());
  x.push_back(p.x());
  y.push_back(p.y());
  z.push_back(p.z());
  vx.push_back(v.x());
  vy.push_back(v.y());
  vz.push_back(v.z());
  wx.push_back(w.x());
  wy.push_back(w.y());
  wz.push_back(w.z());
  for (auto* a : {&fx, &fy, &fz, &tx, &ty, &tz}) a->push_back(0.0);
  for (auto* a : {&radius, &mass, &inv_mass, &inv_inertia}) a->push_back(0.0);
  setRadius(index, r, rho);
  id.push_back(pid);
  material.push_back(mat);
  return index;
}

void ParticleStore::setRadius(ParticleIndex i, double r, double rho) {
  const double m = rho * sphereVolume(r);
  radius[i] = r;
  mass[i] = m;
  inv_mass[i] = 1.0 / m;
  inv_inertia[i] = 1.0 / (0.4 * m * r * r);
}

void ParticleStore::permute(const std::vector<ParticleIndex>& order) {
  forEachArray([&](auto& a) {
    std::remove_reference_t<decltype(a)> out(a.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = a[order[k]];
    a.swap(out);
  });
}

void ParticleStore::compact(const std::vector<char>& keep) {
  forEachArray([&](auto& a) {
    std::size_t w = 0;
    for (std::size_t r = 0; r < a.size(); ++r)
      if (keep[r]) a[w++] = a[r];
    a.resize(w);
  });
}

}  // namespace poreflow::engine
