// Mixing rules of Appendix B and material validation.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/Error.hpp"
#include "engine/core/Material.hpp"

using namespace poreflow::engine;

TEST(Material, EffectiveModuliFollowAppendixB) {
  Material a, b;
  a.youngs_modulus_Pa = 1e7;
  a.poisson_ratio = 0.3;
  b.youngs_modulus_Pa = 2e8;
  b.poisson_ratio = 0.25;
  const PairProperties p = mixMaterials(a, b);
  const double inv_e = (1 - 0.09) / 1e7 + (1 - 0.0625) / 2e8;
  const double inv_g = 2 * (2 - 0.3) * 1.3 / 1e7 + 2 * (2 - 0.25) * 1.25 / 2e8;
  EXPECT_NEAR(p.effective_modulus_Pa, 1 / inv_e, 1e-9 / inv_e);
  EXPECT_NEAR(p.effective_shear_Pa, 1 / inv_g, 1e-9 / inv_g);
  // Like pair of the paper's particles: E* = E / (2 (1 - nu^2)).
  const PairProperties like = mixMaterials(a, a);
  EXPECT_NEAR(like.effective_modulus_Pa, 1e7 / (2 * 0.91), 1e-3);
}

TEST(Material, DampingRatioFromRestitution) {
  EXPECT_EQ(dampingRatioFromRestitution(1.0), 0.0);
  // beta = -ln e / sqrt(ln^2 e + pi^2), computed by hand for e = 0.6: ln 0.6 = -0.510826.
  EXPECT_NEAR(dampingRatioFromRestitution(0.6), 0.510826 / std::sqrt(0.510826 * 0.510826 + M_PI * M_PI), 1e-6);
  // Monotone: more dissipation, larger beta.
  EXPECT_GT(dampingRatioFromRestitution(0.3), dampingRatioFromRestitution(0.6));
  EXPECT_GT(dampingRatioFromRestitution(0.6), dampingRatioFromRestitution(0.9));
}

TEST(Material, LikePairKeepsOwnFrictionAndRestitution) {
  Material m;
  m.sliding_friction = 0.25;
  m.rolling_friction = 0.1;
  m.restitution = 0.9;
  const PairProperties p = mixMaterials(m, m);
  EXPECT_EQ(p.sliding_friction, 0.25);
  EXPECT_EQ(p.rolling_friction, 0.1);
  EXPECT_EQ(p.damping_ratio, dampingRatioFromRestitution(0.9));
}

TEST(Material, PairTableIsSymmetric) {
  Material a{"a"}, b{"b"};
  b.youngs_modulus_Pa = 5e7;
  b.sliding_friction = 0.1;
  const PairTable t({a, b});
  EXPECT_EQ(t(0, 1).effective_modulus_Pa, t(1, 0).effective_modulus_Pa);
  EXPECT_EQ(t(0, 1).sliding_friction, t(1, 0).sliding_friction);
  EXPECT_NEAR(t(0, 1).sliding_friction, 0.2, 1e-15);
}

TEST(Material, InvalidPropertiesAreNamed) {
  auto expectError = [](Material m, const std::string& needle) {
    m.name = "steel";
    try {
      m.validate();
      FAIL() << "accepted an invalid material (" << needle << ")";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("steel"), std::string::npos) << e.what();
    }
  };
  Material m;
  m.restitution = 0.0;
  expectError(m, "e must");
  m = Material{};
  m.restitution = 1.2;
  expectError(m, "e must");
  m = Material{};
  m.sliding_friction = -0.1;
  expectError(m, "mu_s");
  m = Material{};
  m.rolling_friction = std::nan("");
  expectError(m, "mu_r");
  m = Material{};
  m.youngs_modulus_Pa = -1;
  expectError(m, "E_Pa");
  m = Material{};
  m.poisson_ratio = 0.5;
  expectError(m, "nu");
  m = Material{};
  m.density_kg_m3 = 0;
  expectError(m, "rho");
}
