// Validation: a poured bed of 3000 spheres of the paper's material (dp = 0.3 mm, E = 1e7 Pa,
// nu = 0.3, rho = 2000 kg/m^3, e = 0.6, mu_s = 0.3, mu_r = 0.3) in a 3 x 3 mm column (walls in x,
// periodic in y, floor at z = 0), inserted at random with insertRandom and settled with settle().
//
// Checks: the settle criterion is met (mean kinetic energy below 1e-6 m g dp per particle, i.e.
// speeds ~1e-3 sqrt(g dp)) and every particle is slow and inside the box; the packing fraction in
// a central slab, away from the floor, the free surface and the x walls, lies in the range of a
// poured random packing of frictional spheres.
//
// The range 0.54..0.62: monodisperse spheres pack randomly between random loose packing, ~0.55
// in the limit of high friction (Onoda & Liniger 1990, Song et al. 2008), and random close
// packing, ~0.64 for frictionless spheres. Poured under gravity with mu_s = 0.3, spheres settle at
// ~0.58-0.60 (Silbert et al. 2002); rolling resistance lowers this further, and the paper's bed,
// with mu_s = mu_r = 0.3, has phi ~ 0.575. The lower edge leaves room for the loosest frictional
// packings, the upper edge lies well below RCP, which frictional spheres poured at rest do not
// reach: a value outside points at a contact-law or settling defect (too little friction, a
// missing rolling torque, a bed still moving), not at statistics (the slab holds ~800 spheres:
// the sampling scatter of phi is ~0.01; measured 0.5645 with this seed, 0.5711 with seed 7).
// Runtime: 35-65 s on 2 threads (the settling time varies with the seed, 0.10-0.17 s simulated).
//
// The measured volume is exact: each sphere's volume inside the slab (x and z bounded, y the full
// periodic length) is integrated over z, the cross-section being a disc cut by the x strip (closed
// form), with Simpson's rule, which is exact for a sphere fully inside.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"

using namespace poreflow::engine;

namespace {

constexpr double kRadius = 1.5e-4;  // dp = 0.3 mm
constexpr double kDp = 2 * kRadius;
constexpr double kDt = 2.32e-6;     // 0.2 Rayleigh time
constexpr double kLx = 3e-3, kLy = 3e-3;

/// Area of the disc of radius rho centred at 0 with abscissa below u.
double discBelow(double rho, double u) {
  if (u >= rho) return std::numbers::pi * rho * rho;
  if (u <= -rho) return 0.0;
  return u * std::sqrt(rho * rho - u * u) + rho * rho * std::asin(u / rho) +
         0.5 * std::numbers::pi * rho * rho;
}

/// Volume of the sphere (centre xc, zc; radius r) inside a <= x <= b, c <= z <= d (y unbounded).
double sphereInSlab(double xc, double zc, double r, double a, double b, double c, double d) {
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

double packingFraction(const ParticleStore& p, double a, double b, double c, double d) {
  double v = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) v += sphereInSlab(p.x[i], p.z[i], p.radius[i], a, b, c, d);
  return v / ((b - a) * kLy * (d - c));
}

}  // namespace

TEST(PackingVolume, SlabVolumeIsExact) {
  const double r = kRadius, v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(sphereInSlab(0, 0, r, -1, 1, -1, 1), v, 1e-12 * v);
  EXPECT_NEAR(sphereInSlab(0, 0, r, -1, 1, 0, 1), 0.5 * v, 1e-12 * v);
  EXPECT_NEAR(sphereInSlab(0, 0, r, 0, 1, -1, 1), 0.5 * v, 1e-12 * v);
  EXPECT_NEAR(sphereInSlab(0, 0, r, 0, 1, 0, 1), 0.25 * v, 1e-5 * v);
  // A cap of height h = r/2 cut by z: pi h^2 (3r - h)/3.
  const double h = 0.5 * r;
  EXPECT_NEAR(sphereInSlab(0, 0, r, -1, 1, r - h, 1), std::numbers::pi * h * h * (3 * r - h) / 3,
              1e-10 * v);
}

TEST(Packing, PouredBedSettlesAtTheRandomPackingFractionOfFrictionalSpheres) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::size_t count = 3000;
  const double v_solid = count * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  // Insertion column with a loose fraction of 0.25 (random sequential addition jams at ~0.38;
  // with 1000 attempts per sphere it gives up near 0.28 once the wall margins are counted).
  const double fill_height = v_solid / (0.25 * kLx * kLy);

  SimulationConfig c;
  Material m;
  m.name = "paper";
  m.youngs_modulus_Pa = 1e7;
  m.poisson_ratio = 0.3;
  m.density_kg_m3 = 2000;
  m.restitution = 0.6;
  m.sliding_friction = 0.3;
  m.rolling_friction = 0.3;
  c.materials = {m};
  c.box.lo_m = Vec3::Zero();
  c.box.hi_m = Vec3(kLx, kLy, fill_height + 2 * kDp);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Walls};  // z: floor (+ lid)
  c.dt_s = kDt;
  c.seed = 20240611;
  ThreadPool pool(2);
  Simulation sim(c, pool);

  InsertionSpec ins;
  ins.count = count;
  ins.radius_m = kRadius;
  ins.region_lo_m = Vec3::Zero();
  ins.region_hi_m = Vec3(kLx, kLy, fill_height);
  insertRandom(sim, ins);
  ASSERT_EQ(sim.particles().size(), count);

  SettleSpec ss;  // defaults: KE per particle < 1e-6 m g dp, checked every 100 steps
  ss.max_steps = 200000;  // 0.46 s, several times the fall time of the column
  const SettleResult res = settle(sim, ss);
  const double run_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  const auto& p = sim.particles();
  const double mass = p.mass[0], g = 9.81;
  double v_max = 0.0, z_top = 0.0;
  bool inside = true;
  for (std::size_t i = 0; i < p.size(); ++i) {
    v_max = std::max(v_max, p.velocity(static_cast<ParticleIndex>(i)).norm());
    z_top = std::max(z_top, p.z[i]);
    inside = inside && p.x[i] > 0 && p.x[i] < kLx && p.z[i] > 0 && p.z[i] < c.box.hi_m.z();
  }
  std::printf("  settled %d after %llu steps (%.4f s simulated, %.1f s wall); KE/particle "
              "%.2e J = %.2e m g dp; max speed %.2e m/s = %.2e sqrt(g dp)\n",
              res.settled, static_cast<unsigned long long>(res.steps), res.steps * kDt, run_s,
              res.ke_per_particle_J, res.ke_per_particle_J / (mass * g * kDp), v_max,
              v_max / std::sqrt(g * kDp));
  ASSERT_TRUE(res.settled) << "KE criterion not met in " << ss.max_steps << " steps";
  EXPECT_LT(res.ke_per_particle_J, ss.ke_ratio * mass * g * kDp);
  EXPECT_TRUE(inside) << "a particle left the box";
  // Mean speed ~1e-3 sqrt(g dp) at the criterion, and no particle still falling or flying: one
  // falling from even a diameter above the bed would move at sqrt(2 g dp) = 1.4 sqrt(g dp). The
  // last surface spheres rolling into their dips are slower than 0.1 sqrt(g dp) (measured
  // 1.8e-2 and 2.3e-2 sqrt(g dp) in runs that differ only by rounding; the bound leaves room for
  // that chaos without letting a falling sphere pass).
  EXPECT_LT(v_max, 0.1 * std::sqrt(g * kDp));

  // Profile over the full width, for the record.
  std::printf("  phi(z), full width, bins of 1 dp:");
  for (double z = 0; z < z_top + kDp; z += kDp)
    std::printf(" %.3f", packingFraction(p, 0, kLx, z, z + kDp));
  std::printf("\n");

  // Central slab: 5 dp above the floor and below the highest centre, 3 dp from each x wall.
  const double z_lo = 5 * kDp, z_hi = z_top - 5 * kDp;
  const double x_lo = 3 * kDp, x_hi = kLx - 3 * kDp;
  ASSERT_GT(z_hi - z_lo, 10 * kDp) << "bed too shallow: top centre at " << z_top;
  const double phi = packingFraction(p, x_lo, x_hi, z_lo, z_hi);
  const double phi_full_width = packingFraction(p, 0, kLx, z_lo, z_hi);
  const double phi_bed = v_solid / (kLx * kLy * (z_top + kRadius));
  std::printf("  bed top (highest centre) %.3f mm = %.1f dp; phi central slab x [%.2f, %.2f] mm, "
              "z [%.2f, %.2f] mm: %.4f; same z, full width (wall layers included): %.4f; whole "
              "bed to the top surface: %.4f\n",
              z_top * 1e3, z_top / kDp, x_lo * 1e3, x_hi * 1e3, z_lo * 1e3, z_hi * 1e3, phi,
              phi_full_width, phi_bed);
  EXPECT_GT(phi, 0.54);
  EXPECT_LT(phi, 0.62);
}
