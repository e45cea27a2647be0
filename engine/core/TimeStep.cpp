#include "engine/core/TimeStep.hpp"
#include "engine/core/Constants.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace poreflow::engine {

double rayleighTime(double r, const Material& m) {
  const double g = m.youngs_modulus_Pa / (2.0 * (1.0 + m.poisson_ratio));
  return kPi * r * std::sqrt(m.density_kg_m3 / g) / (0.1631 * m.poisson_ratio + 0.8766);
}

double hertzMaxOverlap(double e_eff, double r_eff, double m_eff, double v) {
  return std::pow(15.0 * m_eff * v * v / (16.0 * e_eff * std::sqrt(r_eff)), 0.4);
}

double hertzContactDuration(double e_eff, double r_eff, double m_eff, double v) {
  return 2.9432 * hertzMaxOverlap(e_eff, r_eff, m_eff, v) / v;
}

double defaultTimeStep(double r, const Material& m, double v) {
  const PairProperties pp = mixMaterials(m, m);
  const double mass = m.density_kg_m3 * sphereVolume(r);
  const double tc = hertzContactDuration(pp.effective_modulus_Pa, 0.5 * r, 0.5 * mass, v);
  return std::min(kRayleighFraction * rayleighTime(r, m), tc / kStepsPerContact);
}

}  // namespace poreflow::engine
