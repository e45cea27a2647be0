// Validation: poured beds (PouredBed.hpp) settle at the packing fraction of frictional spheres
// with rolling resistance, and denser without it.
//
// Checks: the settle criterion is met (mean kinetic energy below 1e-6 m g dp per particle, i.e.
// speeds ~1e-3 sqrt(g dp)) and every particle is slow and inside the box; the packing fraction in
// a central slab, away from the floor, the free surface and the x walls.
//
// The bands come from 4 insertion seeds each (test_packing_long.cpp; the means, spreads and each
// seed's phi it measured: docs/validation.md). The literature agrees: monodisperse frictional spheres
// poured at rest settle between random loose packing (~0.55 at high friction, Onoda & Liniger
// 1990) and ~0.60 for mu_s = 0.3 without rolling resistance (Silbert et al. 2002); the paper's bed,
// with mu_s = mu_r = 0.3, has phi ~ 0.575. Bands of the mean +- 4 sd: [0.559, 0.584] with
// rolling resistance, [0.588, 0.607] without. A bed without rolling resistance fails the first;
// a still-moving bed or a missing torque fails both.
#include "PouredBed.hpp"

using namespace poreflow::validation;

// The slab volume against closed forms: a whole sphere, halves, a quarter and a cap.
TEST(PackingVolume, SlabVolumeIsExact) {
  const double r = kRadius, v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(sphereInSlab(0, 0, r, -1, 1, -1, 1), v, 1e-12 * v);
  EXPECT_NEAR(sphereInSlab(0, 0, r, -1, 1, 0, 1), 0.5 * v, 1e-12 * v);
  EXPECT_NEAR(sphereInSlab(0, 0, r, 0, 1, -1, 1), 0.5 * v, 1e-12 * v);
  EXPECT_NEAR(sphereInSlab(0, 0, r, 0, 1, 0, 1), 0.25 * v, 1e-5 * v);
  // A cap of height h = r/2 cut by z: pi h^2 (3r - h)/3.
  const double h = 0.5 * r;
  EXPECT_NEAR(sphereInSlab(0, 0, r, -1, 1, r - h, 1), std::numbers::pi * h * h * (3 * r - h) / 3, 1e-10 * v);
}

namespace {
void expectSettledAndInside(const PouredBed& bed) {
  ASSERT_TRUE(bed.settle.settled) << "KE criterion not met";
  EXPECT_LT(bed.settle.ke_per_particle_J, bed.ke_bound_J);
  EXPECT_TRUE(bed.inside) << "a particle left the box";
  // Mean speed ~1e-3 sqrt(g dp) at the criterion, and no particle still falling or flying: one
  // falling from even a diameter above the bed would move at sqrt(2 g dp) = 1.4 sqrt(g dp). The
  // last surface spheres rolling into their dips are slower than 0.1 sqrt(g dp) (the measured
  // speeds: docs/validation.md).
  EXPECT_LT(bed.v_max, 0.1 * std::sqrt(9.81 * kDp));
}
}  // namespace

TEST(Packing, PouredBedSettlesAtThePackingFractionOfItsRollingResistance) {
  const PouredBed resisting = pour(0.3, 20240611), free = pour(0.0, 20240611);
  expectSettledAndInside(resisting);
  expectSettledAndInside(free);
  std::printf("phi: mu_r 0.3 %.4f, mu_r 0 %.4f\n", resisting.phi, free.phi);
  EXPECT_GT(resisting.phi, 0.559);
  EXPECT_LT(resisting.phi, 0.584);
  EXPECT_GT(free.phi, 0.588);
  EXPECT_LT(free.phi, 0.607);
}
