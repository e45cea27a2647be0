#include "engine/core/Material.hpp"

#include <cmath>
#include <numbers>

#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"

namespace poreflow::engine {

namespace {
void require(bool ok, const std::string& material, const std::string& what) {
  if (!ok) throw InputError("material '" + material + "': " + what);
}
}  // namespace

void Material::validate() const {
  require(std::isfinite(youngs_modulus_Pa) && youngs_modulus_Pa > 0, name, "E_Pa must be a positive number");
  require(std::isfinite(poisson_ratio) && poisson_ratio > -1.0 && poisson_ratio < 0.5, name,
          "nu must lie in (-1, 0.5)");
  require(std::isfinite(density_kg_m3) && density_kg_m3 > 0, name, "rho_kg_m3 must be a positive number");
  require(std::isfinite(restitution) && restitution > 0 && restitution <= 1, name, "e must lie in (0, 1]");
  require(std::isfinite(sliding_friction) && sliding_friction >= 0, name, "mu_s must be >= 0");
  require(std::isfinite(rolling_friction) && rolling_friction >= 0, name, "mu_r must be >= 0");
}

double dampingRatioFromRestitution(double e) {
  const double lne = std::log(e);
  return -lne / std::sqrt(lne * lne + kPi * kPi);
}

PairProperties mixMaterials(const Material& a, const Material& b) {
  const double inv_e = (1 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_Pa +
                       (1 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_Pa;
  const double inv_g = 2 * (2 - a.poisson_ratio) * (1 + a.poisson_ratio) / a.youngs_modulus_Pa +
                       2 * (2 - b.poisson_ratio) * (1 + b.poisson_ratio) / b.youngs_modulus_Pa;
  const double e = 0.5 * (a.restitution + b.restitution);
  return PairProperties{1.0 / inv_e,
                        1.0 / inv_g,
                        dampingRatioFromRestitution(e),
                        0.5 * (a.sliding_friction + b.sliding_friction),
                        0.5 * (a.rolling_friction + b.rolling_friction),
                        std::sqrt(4.0 * inv_e / inv_g)};
}

PairTable::PairTable(const std::vector<Material>& materials) : m_count(materials.size()) {
  m_table.reserve(m_count * m_count);
  for (const auto& a : materials)
    for (const auto& b : materials) m_table.push_back(mixMaterials(a, b));
}

}  // namespace poreflow::engine
