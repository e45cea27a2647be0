#pragma once
/// @file FroudeFit.hpp
/// The paper's Eq. 2 for the maximum flow rate of continuous flow, Fr_m = Theta (D/dp - chi
/// mu_s - xi), fitted by least squares. It is linear in (a, b, c) = (Theta, -Theta chi,
/// -Theta xi): Fr_m = a D/dp + b mu_s + c; the constants and their standard errors follow from
/// (a, b, c) and their covariance s^2 (X^T X)^-1 (s^2 the residual variance) by the delta method.
#include <optional>
#include <vector>

namespace poreflow::engine::experiment {

/// The paper's constants (Sec. IV): Theta 0.057, chi 8.72, xi 1.35.
inline constexpr double kPaperTheta = 0.057, kPaperChi = 8.72, kPaperXi = 1.35;

struct FroudePoint {
  double D_over_dp = 0, mu_s = 0, Fr_m = 0;
};

struct FroudeFit {
  int points = 0;
  double Theta = 0;
  /// chi and xi separately need two or more mu_s; with one, only their sum chi mu_s + xi is
  /// determined (reported as offset) and chi, xi are unset.
  std::optional<double> chi, xi;
  double offset = 0;  ///< chi mu_s + xi at the points' mu_s when chi, xi are unset
  /// Standard errors; unset when there are no more points than constants (no residual).
  std::optional<double> Theta_se, chi_se, xi_se, offset_se;
  double rms_residual = 0;
};

/// Unset with fewer than 2 points, or when all points share one D/dp (no slope).
std::optional<FroudeFit> fitFroude(const std::vector<FroudePoint>& points);

}  // namespace poreflow::engine::experiment
