#include "engine/stats/FroudeFit.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace poreflow::engine::experiment {

std::optional<FroudeFit> fitFroude(const std::vector<FroudePoint>& pts) {
  const auto n = static_cast<Eigen::Index>(pts.size());
  if (n < 2) return std::nullopt;
  bool two_mu = false, two_d = false;
  for (const auto& p : pts) {
    two_mu = two_mu || std::abs(p.mu_s - pts[0].mu_s) > 1e-12;
    two_d = two_d || std::abs(p.D_over_dp - pts[0].D_over_dp) > 1e-12;
  }
  if (!two_d) return std::nullopt;
  const Eigen::Index k = two_mu ? 3 : 2;  // (a, b, c), or (a, c) with one mu_s
  Eigen::MatrixXd X(n, k);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& p = pts[static_cast<std::size_t>(i)];
    X(i, 0) = p.D_over_dp;
    if (two_mu) X(i, 1) = p.mu_s;
    X(i, k - 1) = 1.0;
    y(i) = p.Fr_m;
  }
  const Eigen::MatrixXd XtX = X.transpose() * X;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(XtX);
  const Eigen::VectorXd beta = ldlt.solve(X.transpose() * y);
  const Eigen::VectorXd residual = y - X * beta;
  FroudeFit f;
  f.points = static_cast<int>(n);
  f.rms_residual = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  const double a = beta(0), c = beta(k - 1);
  f.Theta = a;
  std::optional<Eigen::MatrixXd> cov;
  if (n > k) cov = (residual.squaredNorm() / static_cast<double>(n - k)) * ldlt.solve(Eigen::MatrixXd::Identity(k, k));
  // Delta method: the gradient of each constant with respect to (a, [b,] c).
  auto se = [&](const Eigen::VectorXd& grad) -> std::optional<double> {
    if (!cov) return std::nullopt;
    return std::sqrt(std::max(0.0, grad.dot(*cov * grad)));
  };
  Eigen::VectorXd g = Eigen::VectorXd::Zero(k);
  g(0) = 1.0;
  f.Theta_se = se(g);
  if (two_mu) {
    const double b = beta(1);
    f.chi = -b / a;
    f.xi = -c / a;
    g.setZero();
    g(0) = b / (a * a);
    g(1) = -1.0 / a;
    f.chi_se = se(g);
    g.setZero();
    g(0) = c / (a * a);
    g(2) = -1.0 / a;
    f.xi_se = se(g);
  } else {
    f.offset = -c / a;
    g.setZero();
    g(0) = c / (a * a);
    g(1) = -1.0 / a;
    f.offset_se = se(g);
  }
  return f;
}

}  // namespace poreflow::engine::experiment
