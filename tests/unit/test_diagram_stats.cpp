// The statistics behind the phase diagram and the Froude plot (engine/stats): replicas' clogs
// pooled and refitted, and the least-squares fit of Eq. 2 with its standard errors, against data
// built from known constants and an independent Monte Carlo of the estimator's spread.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/stats/FroudeFit.hpp"
#include "engine/stats/PooledClogs.hpp"

using namespace poreflow::engine::experiment;

namespace {

std::vector<FroudePoint> paperPoints(double noise_sd, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, noise_sd);
  std::vector<FroudePoint> pts;
  for (double mu : {0.2, 0.3, 0.4})
    for (double d : {5.0, 6.0, 7.0, 8.0})
      pts.push_back({d, mu, kPaperTheta * (d - kPaperChi * mu - kPaperXi) + (noise_sd > 0 ? noise(rng) : 0.0)});
  return pts;
}

/// Clog lifetimes from a Pareto tail, P(T > tau) = (tau / x_min)^-alpha.
std::vector<double> paretoClogs(int n, double alpha, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> out;
  for (int k = 0; k < n; ++k) out.push_back(0.01 * std::pow(1.0 - u(rng), -1.0 / alpha));
  return out;
}

}  // namespace

// Points on Eq. 2 with the paper's constants give those constants back (to rounding), with
// standard errors of ~0.
TEST(FroudeFit, ExactPointsGiveThePapersConstants) {
  std::mt19937_64 rng(1);
  const auto f = fitFroude(paperPoints(0.0, rng));
  ASSERT_TRUE(f);
  EXPECT_EQ(f->points, 12);
  EXPECT_NEAR(f->Theta, kPaperTheta, 1e-12);
  ASSERT_TRUE(f->chi && f->xi);
  EXPECT_NEAR(*f->chi, kPaperChi, 1e-9);
  EXPECT_NEAR(*f->xi, kPaperXi, 1e-9);
  EXPECT_LT(*f->Theta_se, 1e-9);
  EXPECT_LT(f->rms_residual, 1e-12);
}

// With noise: the standard errors the fit reports match the spread of its estimates over 400
// independent noisy data sets (Monte Carlo), within 15% (the Monte Carlo sd of an sd from 400
// draws is ~3.5%; the delta method for chi and xi is first-order), and the truth lies within
// 3 standard errors of one fit.
TEST(FroudeFit, StandardErrorsMatchTheSpreadOfTheEstimates) {
  std::mt19937_64 rng(42);
  const double sd = 0.003;
  const auto one = fitFroude(paperPoints(sd, rng));
  ASSERT_TRUE(one && one->chi_se && one->xi_se);
  EXPECT_LT(std::abs(one->Theta - kPaperTheta), 3 * *one->Theta_se);
  EXPECT_LT(std::abs(*one->chi - kPaperChi), 3 * *one->chi_se);
  EXPECT_LT(std::abs(*one->xi - kPaperXi), 3 * *one->xi_se);
  std::vector<double> theta, chi, xi;
  double theta_se = 0, chi_se = 0, xi_se = 0;
  const int draws = 400;
  for (int k = 0; k < draws; ++k) {
    const auto f = fitFroude(paperPoints(sd, rng));
    theta.push_back(f->Theta);
    chi.push_back(*f->chi);
    xi.push_back(*f->xi);
    theta_se += *f->Theta_se / draws;
    chi_se += *f->chi_se / draws;
    xi_se += *f->xi_se / draws;
  }
  auto spread = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x / static_cast<double>(v.size());
    for (double x : v) s += (x - m) * (x - m) / static_cast<double>(v.size() - 1);
    return std::sqrt(s);
  };
  EXPECT_NEAR(theta_se / spread(theta), 1.0, 0.15);
  EXPECT_NEAR(chi_se / spread(chi), 1.0, 0.15);
  EXPECT_NEAR(xi_se / spread(xi), 1.0, 0.15);
}

// One mu_s separates only chi mu_s + xi; all points at one D/dp give no fit.
TEST(FroudeFit, OneFrictionGivesOnlyTheOffset) {
  std::vector<FroudePoint> pts;
  for (double d : {5.0, 6.0, 7.0}) pts.push_back({d, 0.3, kPaperTheta * (d - kPaperChi * 0.3 - kPaperXi)});
  const auto f = fitFroude(pts);
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->chi);
  EXPECT_NEAR(f->offset, kPaperChi * 0.3 + kPaperXi, 1e-9);
  EXPECT_FALSE(fitFroude({{5.0, 0.2, 0.1}, {5.0, 0.3, 0.05}}));
  EXPECT_FALSE(fitFroude({{5.0, 0.2, 0.1}}));
}

// Pooling refits the concatenated lifetimes: the pooled alpha is the fit of all clogs together
// (not the mean of the replicas' alphas), and <s> is over all avalanches.
TEST(PooledClogs, ReplicasAreRefittedTogether) {
  std::mt19937_64 rng(3);
  std::vector<ReplicaClogs> reps(3);
  std::vector<double> all;
  for (std::size_t r = 0; r < reps.size(); ++r) {
    reps[r].clog_durations_s = paretoClogs(20 + 40 * static_cast<int>(r), 1.6, rng);
    all.insert(all.end(), reps[r].clog_durations_s.begin(), reps[r].clog_durations_s.end());
    reps[r].avalanche_sizes.assign(reps[r].clog_durations_s.size(), 10 * (r + 1));
  }
  const PooledClogs p = poolReplicas(reps, 10, 200);
  const auto direct = fitPowerLawTail(all, std::nullopt, 10);
  ASSERT_TRUE(p.tail.fit && direct);
  EXPECT_DOUBLE_EQ(p.tail.fit->alpha, direct->alpha);
  EXPECT_EQ(p.n_clogs, all.size());
  EXPECT_EQ(p.replicas, 3);
  // 20 avalanches of 10, 60 of 20, 100 of 30 exits.
  EXPECT_NEAR(*p.mean_avalanche_size, (20 * 10 + 60 * 20 + 100 * 30) / 180.0, 1e-12);
  ASSERT_TRUE(p.tail.alpha_ci);
  EXPECT_LT((*p.tail.alpha_ci)[0], p.tail.fit->alpha);
  EXPECT_GT((*p.tail.alpha_ci)[1], p.tail.fit->alpha);
  EXPECT_EQ(p.state, p.tail.fit->alpha > 1 ? FlowState::Intermittent : FlowState::Clogged);
  // The 180 lifetimes drawn with alpha = 1.6: the pooled fit finds it within its CI's reach.
  EXPECT_NEAR(p.tail.fit->alpha, 1.6, 0.4);
}

TEST(PooledClogs, TheStateFollowsArrestsClogsAndTheFit) {
  std::mt19937_64 rng(5);
  ReplicaClogs flowing, arrested, few, many;
  arrested.arrested = true;
  arrested.censored_clog_s = 0.2;
  few.clog_durations_s = {0.02, 0.05};
  many.clog_durations_s = paretoClogs(200, 0.7, rng);
  EXPECT_EQ(poolReplicas({flowing, flowing}).state, FlowState::Continuous);
  EXPECT_EQ(poolReplicas({flowing, arrested}).state, FlowState::Clogged);  // an arrest was seen
  EXPECT_TRUE(poolReplicas({flowing, arrested}).state_certain);
  EXPECT_EQ(poolReplicas({flowing, few}).state, FlowState::Undecided);
  const PooledClogs heavy = poolReplicas({few, many}, 10, 200);
  EXPECT_EQ(heavy.state, FlowState::Clogged);  // alpha <= 1: <tau> diverges
  EXPECT_EQ(poolReplicas({}).state, FlowState::Undecided);
}
