#pragma once
/// @file Constants.hpp
/// The constants the engine shares: one definition each.
#include <numbers>

namespace poreflow::engine {

inline constexpr double kPi = std::numbers::pi;
/// Standard gravity's magnitude [m/s^2], the paper's g (it points along -z).
inline constexpr double kG_m_per_s2 = 9.81;

/// Volume of a sphere of radius r [m^3].
constexpr double sphereVolume(double r_m) { return 4.0 / 3.0 * kPi * r_m * r_m * r_m; }

}  // namespace poreflow::engine
