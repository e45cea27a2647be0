#pragma once
/// @file PouredBed.hpp
/// A poured bed of 3000 paper spheres (dp = 0.3 mm, E = 1e7 Pa, nu = 0.3, rho = 2000 kg/m^3,
/// e = 0.6, mu_s = 0.3, mu_r as given) in a 3 x 3 mm column (walls in x, periodic in y, floor at
/// z = 0), inserted at random with insertRandom and settled with settle(), and the exact packing
/// fraction of a central slab: each sphere's volume inside it (x and z bounded, y the full
/// periodic length) integrated over z, the cross-section being a disc cut by the x strip (closed
/// form), with Simpson's rule, exact for a sphere fully inside. Shared by test_packing.cpp and
/// test_packing_long.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <utility>
#include <vector>

#include "ImpactHarness.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"

namespace poreflow::validation {

using namespace poreflow::engine;

// kRadius (0.15 mm, dp = 0.3 mm) is the impact harness's paper sphere.
inline constexpr double kDp = 2 * kRadius;
inline constexpr double kDt = 2.32e-6;  // 0.2 Rayleigh time
inline constexpr double kLx = 3e-3, kLy = 3e-3;

/// Area of the disc of radius rho centred at 0 with abscissa below u.
inline double discBelow(double rho, double u) {
  if (u >= rho) return std::numbers::pi * rho * rho;
  if (u <= -rho) return 0.0;
  return u * std::sqrt(rho * rho - u * u) + rho * rho * std::asin(u / rho) + 0.5 * std::numbers::pi * rho * rho;
}

/// Volume of the sphere (centre xc, zc; radius r) inside a <= x <= b, c <= z <= d (y unbounded).
inline double sphereInSlab(double xc, double zc, double r, double a, double b, double c, double d) {
  const double z0 = std::max(c, zc - r), z1 = std::min(d, zc + r);
  if (z1 <= z0 || xc + r <= a || xc - r >= b) return 0.0;
  const int n = 256;  // even
  const double h = (z1 - z0) / n;
  auto area = [&](double z) {
    const double rho2 = r * r - (z - zc) * (z - zc);
    if (rho2 <= 0) return 0.0;
    const double rho = std::sqrt(rho2);
    return discBelow(rho, b - xc) - discBelow(rho, a - xc);
  };
  double s = area(z0) + area(z1);
  for (int k = 1; k < n; ++k) s += (k % 2 ? 4.0 : 2.0) * area(z0 + k * h);
  return s * h / 3.0;
}

inline double packingFraction(const ParticleStore& p, double a, double b, double c, double d) {
  double v = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) v += sphereInSlab(p.x[i], p.z[i], p.radius[i], a, b, c, d);
  return v / ((b - a) * kLy * (d - c));
}

/// A bed of 3000 spheres poured and settled with the given rolling friction and insertion seed.
struct PouredBed {
  SettleResult settle;
  double run_s = 0, v_max = 0, z_top = 0, ke_bound_J = 0;
  bool inside = true;
  double phi = 0;  ///< the central slab's packing fraction
};

inline PouredBed pour(double mu_r, std::uint64_t seed) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::size_t count = 3000;
  const double v_solid = count * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  // Insertion column with a loose fraction of 0.25 (random sequential addition jams at ~0.38;
  // with 1000 attempts per sphere it gives up near 0.28 once the wall margins are counted).
  const double fill_height = v_solid / (0.25 * kLx * kLy);

  SimulationConfig c;
  c.materials = {paperMaterial(0.6, 0.3, mu_r)};
  c.box.lo_m = Vec3::Zero();
  c.box.hi_m = Vec3(kLx, kLy, fill_height + 2 * kDp);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Walls};  // z: floor (+ lid)
  c.dt_s = kDt;
  c.seed = seed;
  ThreadPool pool(2);
  Simulation sim(c, pool);

  InsertionSpec ins;
  ins.count = count;
  ins.radius_m = kRadius;
  ins.region_lo_m = Vec3::Zero();
  ins.region_hi_m = Vec3(kLx, kLy, fill_height);
  insertRandom(sim, ins);
  EXPECT_EQ(sim.particles().size(), count);

  SettleSpec ss;          // defaults: KE per particle < 1e-6 m g dp, checked every 100 steps
  ss.max_steps = 200000;  // 0.46 s, several times the fall time of the column
  PouredBed bed;
  bed.settle = settle(sim, ss);
  bed.run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  const auto& p = sim.particles();
  const double mass = p.mass[0], g = 9.81;
  bed.ke_bound_J = ss.ke_ratio * mass * g * kDp;
  for (std::size_t i = 0; i < p.size(); ++i) {
    bed.v_max = std::max(bed.v_max, p.velocity(static_cast<ParticleIndex>(i)).norm());
    bed.z_top = std::max(bed.z_top, p.z[i]);
    bed.inside = bed.inside && p.x[i] > 0 && p.x[i] < kLx && p.z[i] > 0 && p.z[i] < c.box.hi_m.z();
  }
  std::printf(
      "  mu_r %.2f, seed %llu: settled %d after %llu steps (%.4f s simulated, %.1f s wall); KE/particle "
      "%.2e J = %.2e m g dp; max speed %.2e m/s = %.2e sqrt(g dp)\n",
      mu_r, static_cast<unsigned long long>(seed), bed.settle.settled,
      static_cast<unsigned long long>(bed.settle.steps), static_cast<double>(bed.settle.steps) * kDt, bed.run_s,
      bed.settle.ke_per_particle_J, bed.settle.ke_per_particle_J / (mass * g * kDp), bed.v_max,
      bed.v_max / std::sqrt(g * kDp));
  // Profile over the full width, for the record.
  std::printf("  phi(z), full width, bins of 1 dp:");
  for (double z = 0; z < bed.z_top + kDp; z += kDp) std::printf(" %.3f", packingFraction(p, 0, kLx, z, z + kDp));
  std::printf("\n");

  // Central slab: 5 dp above the floor and below the highest centre, 3 dp from each x wall.
  const double z_lo = 5 * kDp, z_hi = bed.z_top - 5 * kDp;
  const double x_lo = 3 * kDp, x_hi = kLx - 3 * kDp;
  EXPECT_GT(z_hi - z_lo, 10 * kDp) << "bed too shallow: top centre at " << bed.z_top;
  bed.phi = packingFraction(p, x_lo, x_hi, z_lo, z_hi);
  const double phi_full_width = packingFraction(p, 0, kLx, z_lo, z_hi);
  const double phi_bed = v_solid / (kLx * kLy * (bed.z_top + kRadius));
  std::printf(
      "  bed top (highest centre) %.3f mm = %.1f dp; phi central slab x [%.2f, %.2f] mm, "
      "z [%.2f, %.2f] mm: %.4f; same z, full width (wall layers included): %.4f; whole "
      "bed to the top surface: %.4f\n",
      bed.z_top * 1e3, bed.z_top / kDp, x_lo * 1e3, x_hi * 1e3, z_lo * 1e3, z_hi * 1e3, bed.phi, phi_full_width,
      phi_bed);
  return bed;
}

}  // namespace poreflow::validation
