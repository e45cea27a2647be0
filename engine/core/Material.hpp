#pragma once
/// @file Material.hpp
/// Per-material properties and the mixing rules that turn two materials into the properties of
/// their contact (paper Appendix B, Eqs. B3-B4).
#include <string>
#include <vector>

#include "engine/core/Types.hpp"

namespace poreflow::engine {

/// One material. Particles, walls and (later) frame struts each reference one.
struct Material {
  std::string name;
  double youngs_modulus_Pa = 1e7;  ///< E_i [Pa], paper Table I
  double poisson_ratio = 0.3;      ///< nu_i [-], paper Table I
  double density_kg_m3 = 2000.0;   ///< rho [kg/m^3], paper Table I
  double restitution = 0.6;        ///< e in (0, 1], paper Table I
  double sliding_friction = 0.3;   ///< mu_s >= 0, paper Table I
  double rolling_friction = 0.3;   ///< mu_r >= 0, paper Table I

  /// Throws InputError naming the field if any property is out of range.
  void validate() const;
};

/// Properties of a contact between two materials, precomputed once per material pair.
struct PairProperties {
  double effective_modulus_Pa;  ///< E*, 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j   (Eq. B3a)
  double effective_shear_Pa;    ///< G*, 1/G* = 2(2-nu_i)(1+nu_i)/E_i + (same for j)
  double damping_ratio;         ///< beta = -ln e / sqrt(ln^2 e + pi^2)  (below Eq. B4), >= 0
  double sliding_friction;      ///< mu_s of the pair
  double rolling_friction;      ///< mu_r of the pair
  /// sqrt(k_T / k_n) = sqrt(4 G* / E*): eta_T = eta_N times this (both from Eq. B4), which
  /// spares the contact loop a square root.
  double tangential_damping_factor;
};

/// Damping factor beta of the paper for a coefficient of restitution e in (0, 1].
double dampingRatioFromRestitution(double restitution);

/// Mixing rules. E* and G* follow Appendix B. The paper is silent on e, mu_s and mu_r for two
/// different materials; we take the arithmetic mean (which is the material's own value for a
/// like pair, the only case the paper uses) and say so in docs/engine.md ("Contact law").
PairProperties mixMaterials(const Material& a, const Material& b);

/// Table of PairProperties for every ordered pair of materials, row-major.
class PairTable {
 public:
  PairTable() = default;
  explicit PairTable(const std::vector<Material>& materials);
  const PairProperties& operator()(MaterialIndex a, MaterialIndex b) const {
    return m_table[static_cast<std::size_t>(a) * m_count + b];
  }
  std::size_t materialCount() const { return m_count; }

 private:
  std::size_t m_count = 0;
  std::vector<PairProperties> m_table;
};

}  // namespace poreflow::engine
