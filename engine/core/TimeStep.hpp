#pragma once
/// @file TimeStep.hpp
/// Time-step criteria: the Rayleigh time and the Hertz contact duration.
#include "engine/core/Material.hpp"

namespace poreflow::engine {

/// Rayleigh time T_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766) [s], G = E / (2(1+nu)) the
/// particle's shear modulus: the time a Rayleigh wave takes to cross the sphere.
double rayleighTime(double radius_m, const Material& m);

/// Maximum overlap of a head-on Hertz impact at speed v without damping:
/// delta_max = (15 m* v^2 / (16 E* sqrt(R)))^(2/5) [m].
double hertzMaxOverlap(double effective_modulus_Pa, double reduced_radius_m, double effective_mass_kg,
                       double impact_speed_m_per_s);

/// Duration of that impact, t_c = 2.9432 delta_max / v [s] (2 * integral_0^1 dx/sqrt(1-x^2.5)).
double hertzContactDuration(double effective_modulus_Pa, double reduced_radius_m, double effective_mass_kg,
                            double impact_speed_m_per_s);

/// Default fraction of the Rayleigh time used as the step.
inline constexpr double kRayleighFraction = 0.2;
/// Minimum number of steps per Hertz contact at the expected impact speed.
inline constexpr double kStepsPerContact = 20.0;

/// Default step for spheres of the given smallest radius and material:
/// min(0.2 T_R, t_c(v_expected) / 20), t_c for two such spheres meeting head on.
double defaultTimeStep(double min_radius_m, const Material& m, double expected_impact_speed_m_per_s);

}  // namespace poreflow::engine
