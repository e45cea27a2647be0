// Clog statistics (engine/stats/ClogStatistics.hpp): synthetic exit sequences with a known
// truth (Pareto clog lifetimes, exponential flowing gaps), hand-made sequences with exact answers,
// and bad input.
#include "engine/stats/ClogStatistics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <set>

#include "engine/core/Error.hpp"
#include "engine/core/Rng.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;

namespace {

double pareto(Rng& rng, double x_min, double alpha) { return x_min * std::pow(1.0 - rng.uniform(), -1.0 / alpha); }
double exponential(Rng& rng, double mean) { return -mean * std::log(1.0 - rng.uniform()); }

// Exit times: avalanches (geometric sizes, mean s_mean, >= 1) with exponential flowing gaps of
// mean flow_gap_s, separated by the given clog durations; the first exit at t = 0.
std::vector<double> exitsWithClogs(const std::vector<double>& clogs, Rng& rng, double flow_gap_s = 1e-3,
                                   double s_mean = 20) {
  std::vector<double> t;
  double now = 0;
  for (std::size_t k = 0; k <= clogs.size(); ++k) {
    const auto s = 1 + static_cast<std::size_t>(exponential(rng, s_mean - 1));
    for (std::size_t e = 0; e < s; ++e) {
      if (!t.empty()) now += (e == 0) ? clogs[k - 1] : exponential(rng, flow_gap_s);
      t.push_back(now);
    }
  }
  return t;
}

std::vector<double> paretoSample(Rng& rng, std::size_t n, double x_min, double alpha) {
  std::vector<double> v(n);
  for (double& x : v) x = pareto(rng, x_min, alpha);
  return v;
}

template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

}  // namespace

// Known truth: 300 Pareto clogs (x_min = 0.1 s) among flowing gaps of ~1 ms, t_c = 0.05 s given.
// Tolerance: the MLE's standard error is alpha / sqrt(n_tail); we accept 4 of them (a fixed seed
// makes the test deterministic; 4 sigma keeps a correct estimator far from failing on reseeding)
// and require the bootstrap CI to contain the truth (the coverage test checks its rate).
TEST(ClogStatistics, RecoversParetoExponentWithinCi) {
  for (const double alpha : {0.7, 1.5, 2.5}) {
    Rng rng(1000 + static_cast<std::uint64_t>(alpha * 10));
    const auto t = exitsWithClogs(paretoSample(rng, 300, 0.1, alpha), rng);
    ClogStatsOptions o;
    o.t_c_s = 0.05;
    const ClogStats r = analyseExits(t, o);
    ASSERT_EQ(r.nClogs(), 300u);
    ASSERT_TRUE(r.fit && r.alpha_ci);
    const double se = alpha / std::sqrt(r.fit->n_tail);
    std::printf(
        "alpha true %.2f: fit %.3f (x_min %.4f s, n_tail %d), CI [%.3f, %.3f], KS %.4f, "
        "gof p %.2f, P(alpha>1) %.3f, state %s%s\n",
        alpha, r.fit->alpha, r.fit->x_min_s, r.fit->n_tail, (*r.alpha_ci)[0], (*r.alpha_ci)[1], r.fit->ks_distance,
        r.gof_p_value.value_or(-1), r.p_alpha_gt_1.value_or(-1), toString(r.state).c_str(),
        r.state_certain ? " (certain)" : "");
    EXPECT_NEAR(r.fit->alpha, alpha, 4 * se);
    EXPECT_LE((*r.alpha_ci)[0], alpha);
    EXPECT_GE((*r.alpha_ci)[1], alpha);
    EXPECT_GE(r.fit->x_min_s, 0.1);  // x_min is a clog duration, and all are >= 0.1
    // The fit of a true power law is not rejected (p is uniform under the truth: > 0.01 fails
    // 1% of seeds; this one is fixed).
    ASSERT_TRUE(r.gof_p_value);
    EXPECT_GT(*r.gof_p_value, 0.01);
    EXPECT_EQ(r.state, alpha <= 1 ? FlowState::Clogged : FlowState::Intermittent);
    EXPECT_TRUE(r.state_certain);  // 300 clogs put the CI clear of 1 for these three exponents
  }
}

// Coverage of the 95% percentile bootstrap CI: 200 datasets of 100 clogs (alpha = 1.5), 200
// resamples each. Under correct coverage the number covered is Binomial(200, 0.95): mean 190,
// sd 3.1. We accept 176..199 (88%..99.5%, i.e. -4.5 sd .. +2.9 sd); below, the CI is too
// narrow, at 200/200 it is suspiciously wide.
TEST(ClogStatistics, BootstrapCiCoversTheTruthAt95Percent) {
  const double alpha = 1.5;
  int covered = 0, fitted = 0;
  double mean_alpha = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    Rng rng(seed * 7919);
    const auto clogs = paretoSample(rng, 100, 0.1, alpha);
    ClogStatsOptions o;
    o.t_c_s = 0.05;
    o.bootstrap = 200;
    o.gof_sets = 0;
    o.seed = seed;
    const ClogStats r = analyseExits(exitsWithClogs(clogs, rng, 1e-3, 5), o);
    if (!r.fit || !r.alpha_ci) continue;
    ++fitted;
    mean_alpha += r.fit->alpha;
    if ((*r.alpha_ci)[0] <= alpha && alpha <= (*r.alpha_ci)[1]) ++covered;
  }
  std::printf("coverage %d / %d, mean alpha %.3f (truth %.2f)\n", covered, fitted, mean_alpha / fitted, alpha);
  EXPECT_EQ(fitted, 200);
  EXPECT_GE(covered, 176);
  EXPECT_LE(covered, 199);
  // Mean over 200 fits: sd of one fit ~ alpha/sqrt(n_tail) ~ 0.2, of the mean ~ 0.015; 0.1
  // allows the small remaining bias of the x_min choice.
  EXPECT_NEAR(mean_alpha / fitted, alpha, 0.1);
}

// Body + tail: 60% of clogs exponential (mean 0.3 s) below x0 = 1 s, 40% Pareto (alpha 1.5)
// above. KS should put x_min near x0: we accept [0.8, 1.6] x0 (above x0 the fit stays right but
// wastes data; well below, body values would bend the fit, which KS penalises), alpha within 20%.
TEST(ClogStatistics, FindsXminAtTheBodyTailTransition) {
  Rng rng(77);
  std::vector<double> d;
  for (int i = 0; i < 2000; ++i) {
    if (rng.uniform() < 0.4) {
      d.push_back(pareto(rng, 1.0, 1.5));
    } else {
      double x;
      do x = 0.05 + exponential(rng, 0.3);
      while (x >= 1.0);
      d.push_back(x);
    }
  }
  const auto f = fitPowerLawTail(d, std::nullopt, 10);
  ASSERT_TRUE(f);
  std::printf("mixture: x_min %.3f (x0 1.0), alpha %.3f (1.5), n_tail %d, KS %.4f\n", f->x_min_s, f->alpha, f->n_tail,
              f->ks_distance);
  EXPECT_GE(f->x_min_s, 0.8);
  EXPECT_LE(f->x_min_s, 1.6);
  EXPECT_NEAR(f->alpha, 1.5, 0.3);
}

// Censoring, closed form by hand: durations 1, 2, 4, 8, 16 and a censored 32; min_tail = 5 leaves
// x_min = 1 the only candidate. S = (0+1+2+3+4+5) ln 2 = 15 ln 2, alpha = (k-1)/S = 4/(15 ln 2).
// Without the censored clog S = 10 ln 2: alpha larger (a clog known to last >= 32 s makes the
// tail heavier). KS against Kaplan-Meier: survival 5/6, 4/6, ... 1/6 after each event, flat to 32.
TEST(ClogStatistics, CensoredMleEqualsClosedForm) {
  const std::vector<double> d = {16, 1, 4, 2, 8};
  const auto f = fitPowerLawTail(d, 32.0, 5);
  ASSERT_TRUE(f);
  const double alpha = 4.0 / (15.0 * std::log(2.0));
  EXPECT_NEAR(f->alpha, alpha, 1e-14);
  EXPECT_EQ(f->x_min_s, 1.0);
  EXPECT_EQ(f->n_tail, 5);
  EXPECT_TRUE(f->censored_in_tail);
  double ks = 0, surv = 1;
  for (double tau : {1.0, 2.0, 4.0, 8.0, 16.0}) {
    const double model = std::pow(tau, -alpha);
    ks = std::max(ks, std::abs(surv - model));
    surv -= 1.0 / 6.0;
    ks = std::max(ks, std::abs(surv - model));
  }
  ks = std::max(ks, std::abs(1.0 / 6.0 - std::pow(32.0, -alpha)));
  EXPECT_NEAR(f->ks_distance, ks, 1e-12);

  const auto g = fitPowerLawTail(d, std::nullopt, 5);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->alpha, 4.0 / (10.0 * std::log(2.0)), 1e-14);
  EXPECT_GT(g->alpha, f->alpha);
  EXPECT_FALSE(g->censored_in_tail);
  // A censored value below x_min carries no tail information and changes nothing.
  const auto h = fitPowerLawTail(d, 0.5, 5);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->alpha, g->alpha);
  EXPECT_FALSE(h->censored_in_tail);
}

// A heavy-tailed run (alpha 0.8) ending inside a long clog: the censored clog enters the fit, the
// alpha equals the closed form at the chosen x_min, and dropping the censored clog (window closed
// at the last exit) raises alpha.
TEST(ClogStatistics, CensoredFinalClogInARun) {
  Rng rng(5);
  const auto t = exitsWithClogs(paretoSample(rng, 150, 0.1, 0.8), rng);
  ClogStatsOptions o;
  o.t_c_s = 0.05;
  o.t_end_s = t.back() + 400.0;  // far beyond the longest clog seen
  o.bootstrap = 100;
  o.gof_sets = 0;
  const ClogStats r = analyseExits(t, o);
  ASSERT_TRUE(r.censored_clog_s && r.fit);
  EXPECT_DOUBLE_EQ(*r.censored_clog_s, 400.0);
  EXPECT_TRUE(r.fit->censored_in_tail);
  EXPECT_EQ(r.last_avalanche_size, 0u);
  const double x = r.fit->x_min_s;
  int k = 0;
  double s = std::log(400.0 / x);
  for (double d : r.clog_durations_s)
    if (d >= x) ++k, s += std::log(d / x);
  EXPECT_EQ(k, r.fit->n_tail);
  EXPECT_NEAR(r.fit->alpha, (k - 1) / s, 1e-12);

  ClogStatsOptions o2 = o;
  o2.t_end_s.reset();
  const ClogStats r2 = analyseExits(t, o2);
  ASSERT_TRUE(r2.fit);
  EXPECT_FALSE(r2.censored_clog_s);
  std::printf("alpha with censored clog %.3f, without %.3f\n", r.fit->alpha, r2.fit->alpha);
  EXPECT_GT(r2.fit->alpha, r.fit->alpha);
}

// Steady Poisson flow (exponential gaps, 1000 exits/s), automatic t_c: no clog, continuous, on
// several seeds and lengths (by construction P(any false clog) <= 1% per run, header).
TEST(ClogStatistics, PoissonFlowIsContinuous) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Rng rng(seed);
    const std::size_t n = seed <= 3 ? 20000 : 500;
    std::vector<double> t(n);
    double now = 0, max_gap = 0;
    for (double& x : t) {
      const double g = exponential(rng, 1e-3);
      max_gap = std::max(max_gap, g);
      x = (now += g);
    }
    ClogStatsOptions o;  // automatic t_c; few resamples, so that a regression fails fast
    o.bootstrap = 20;
    o.gof_sets = 0;
    const ClogStats r = analyseExits(t, o);
    ASSERT_TRUE(r.t_c_s);
    EXPECT_TRUE(r.t_c_automatic);
    EXPECT_EQ(r.nClogs(), 0u) << "seed " << seed;
    EXPECT_GT(*r.t_c_s, max_gap);
    EXPECT_EQ(r.state, FlowState::Continuous);
    EXPECT_TRUE(r.state_certain);
    EXPECT_EQ(r.first_avalanche_size, n);
    EXPECT_EQ(r.last_avalanche_size, 0u);
    EXPECT_FALSE(r.fit);
    if (seed == 1)
      std::printf("Poisson n=%zu: automatic t_c %.4f s = %.1f x mean gap, largest gap %.4f s\n", n, *r.t_c_s,
                  *r.t_c_s / 1e-3, max_gap);
  }
}

TEST(ClogStatistics, TooFewClogsIsUndecidedAndArrestIsClogged) {
  Rng rng(9);
  const auto t = exitsWithClogs({0.3, 1.0, 0.2, 2.0, 0.5}, rng);
  ClogStatsOptions o;
  o.t_c_s = 0.05;
  const ClogStats r = analyseExits(t, o);
  EXPECT_EQ(r.nClogs(), 5u);
  EXPECT_EQ(r.state, FlowState::Undecided);
  EXPECT_FALSE(r.state_certain);
  EXPECT_FALSE(r.fit);
  EXPECT_TRUE(toJson(r)["alpha"].is_null());

  o.arrested = true;
  o.t_end_s = t.back() + 30.0;
  const ClogStats a = analyseExits(t, o);
  EXPECT_EQ(a.state, FlowState::Clogged);
  EXPECT_TRUE(a.state_certain);
  ASSERT_TRUE(a.censored_clog_s);
  EXPECT_DOUBLE_EQ(*a.censored_clog_s, 30.0);
  EXPECT_EQ(a.last_avalanche_size, 0u);
  // Arrested even without any earlier clog, and with t_end at the last exit (length 0).
  ClogStatsOptions o2;
  o2.arrested = true;
  const ClogStats b = analyseExits({0.0, 0.001, 0.002}, o2);
  EXPECT_EQ(b.state, FlowState::Clogged);
  EXPECT_EQ(b.first_avalanche_size, 3u);
}

// Automatic t_c on a flowing sequence (gaps ~1 ms) with 200 blockages of 0.5..5 s: t_c lies
// between the longest flowing gap and the shortest blockage, every blockage is found and nothing
// else; halving or doubling t_c stays in the empty band, so alpha does not move.
TEST(ClogStatistics, AutomaticThresholdSeparatesFlowFromBlockages) {
  Rng rng(21);
  std::vector<double> blocks(200);
  for (double& b : blocks) b = 0.5 * std::pow(10.0, rng.uniform());
  const auto t = exitsWithClogs(blocks, rng);
  double max_flow = 0;
  for (std::size_t i = 0; i + 1 < t.size(); ++i)
    if (t[i + 1] - t[i] < 0.4) max_flow = std::max(max_flow, t[i + 1] - t[i]);
  ClogStatsOptions o;
  o.bootstrap = 0;
  o.gof_sets = 0;
  const ClogStats r = analyseExits(t, o);
  ASSERT_TRUE(r.t_c_s);
  std::printf("automatic t_c %.4f s between flowing max %.4f s and blockage min %.4f s\n", *r.t_c_s, max_flow,
              *std::min_element(blocks.begin(), blocks.end()));
  EXPECT_TRUE(r.t_c_automatic);
  EXPECT_GT(*r.t_c_s, max_flow);
  EXPECT_LT(*r.t_c_s, *std::min_element(blocks.begin(), blocks.end()));
  // The same durations in the same order; they come back as differences of exit times, so equal
  // to rounding (1e-9 s: the exit times reach ~1e3 s, where an ulp is ~1e-13 s).
  ASSERT_EQ(r.clog_durations_s.size(), blocks.size());
  for (std::size_t k = 0; k < blocks.size(); ++k) EXPECT_NEAR(r.clog_durations_s[k], blocks[k], 1e-9) << k;
  ASSERT_TRUE(r.fit && r.alpha_at_half_t_c && r.alpha_at_double_t_c);
  EXPECT_EQ(*r.alpha_at_half_t_c, r.fit->alpha);
  EXPECT_EQ(*r.alpha_at_double_t_c, r.fit->alpha);
}

// The hard case for plain Otsu: few, short blockages (30..100 ms, 30-100 mean gaps) among
// avalanches of ~100 exits. Blockages are 1% of the gaps, and the widest split of ln(gap) cuts
// the flowing mode itself (this test fails without the restriction to splits above F x median).
TEST(ClogStatistics, AutomaticThresholdFindsRareShortBlockages) {
  Rng rng(34);
  std::vector<double> blocks(150);
  for (double& b : blocks) b = 0.03 * std::pow(10.0 / 3.0, rng.uniform());
  const auto t = exitsWithClogs(blocks, rng, 1e-3, 100);
  double max_flow = 0;
  for (std::size_t i = 0; i + 1 < t.size(); ++i)
    if (t[i + 1] - t[i] < 0.029) max_flow = std::max(max_flow, t[i + 1] - t[i]);
  ClogStatsOptions o;
  o.bootstrap = 0;
  o.gof_sets = 0;
  const ClogStats r = analyseExits(t, o);
  ASSERT_TRUE(r.t_c_s);
  std::printf("%zu exits: automatic t_c %.4f s between flowing max %.4f s and blockage min %.4f s\n", t.size(),
              *r.t_c_s, max_flow, *std::min_element(blocks.begin(), blocks.end()));
  EXPECT_GT(*r.t_c_s, max_flow);
  EXPECT_LT(*r.t_c_s, *std::min_element(blocks.begin(), blocks.end()));
  EXPECT_EQ(r.nClogs(), blocks.size());
}

// Hand-made sequence, all times exact in binary. t_c = 0.5 s; window [0, 12.25].
// exits   1.0 1.125 1.25 | 3.25 3.375 | 4.875 5.0 5.125 5.25 | 8.25 | (open to 12.25)
// clogs              2.0          1.5                     3.0      censored 4.0
// first avalanche 3 (cut by the window start), complete 2, 4, 1 (the last one closed by the
// censored clog), last (cut at the end) 0; lead-in 1.0 s.
TEST(ClogStatistics, AvalancheSegmentationIsExact) {
  const std::vector<double> t = {1.0, 1.125, 1.25, 3.25, 3.375, 4.875, 5.0, 5.125, 5.25, 8.25};
  ClogStatsOptions o;
  o.t_c_s = 0.5;
  o.t_start_s = 0.0;
  o.t_end_s = 12.25;
  const ClogStats r = analyseExits(t, o);
  EXPECT_EQ(r.clog_durations_s, (std::vector<double>{2.0, 1.5, 3.0}));
  ASSERT_TRUE(r.censored_clog_s);
  EXPECT_EQ(*r.censored_clog_s, 4.0);
  EXPECT_EQ(r.first_avalanche_size, 3u);
  EXPECT_EQ(r.avalanche_sizes, (std::vector<std::size_t>{2, 4, 1}));
  EXPECT_EQ(r.last_avalanche_size, 0u);
  EXPECT_EQ(r.lead_in_s, 1.0);
  EXPECT_DOUBLE_EQ(*r.mean_clog_s, 6.5 / 3);
  EXPECT_DOUBLE_EQ(*r.mean_avalanche_size, 7.0 / 3);
  EXPECT_EQ(r.state, FlowState::Undecided);

  // Window closed at the last exit: no censored clog, the exit at 8.25 is a cut last avalanche.
  o.t_end_s.reset();
  const ClogStats c = analyseExits(t, o);
  EXPECT_FALSE(c.censored_clog_s);
  EXPECT_EQ(c.avalanche_sizes, (std::vector<std::size_t>{2, 4}));
  EXPECT_EQ(c.first_avalanche_size, 3u);
  EXPECT_EQ(c.last_avalanche_size, 1u);
  // A long lead-in is not a clog.
  o.t_start_s = -100.0;
  EXPECT_EQ(analyseExits(t, o).nClogs(), 3u);
  // No clog at all: every exit in the one (first) avalanche.
  o.t_c_s = 10.0;
  const ClogStats n = analyseExits(t, o);
  EXPECT_EQ(n.first_avalanche_size, 10u);
  EXPECT_EQ(n.last_avalanche_size, 0u);
  EXPECT_TRUE(n.avalanche_sizes.empty());
  EXPECT_EQ(n.state, FlowState::Continuous);
  // Simultaneous exits (one step) are allowed and are a flowing gap of 0.
  const ClogStats z = analyseExits({0.0, 0.0, 1.0, 1.0, 1.0}, o);
  EXPECT_EQ(z.n_exits, 5u);
}

// Nothing to tell clogs by. No exit in a given window: undecided (the flow may not have started),
// clogged when the run ended arrested; without a window an empty list stays an error (below). One
// exit with an automatic t_c: no gap, no threshold, so not "continuous" either.
TEST(ClogStatistics, NoExitOrNoGapIsUndecidedUnlessArrested) {
  ClogStatsOptions o;
  o.t_start_s = 0.0;
  o.t_end_s = 2.0;
  const ClogStats none = analyseExits({}, o);
  EXPECT_EQ(none.n_exits, 0u);
  EXPECT_EQ(none.nClogs(), 0u);
  EXPECT_FALSE(none.censored_clog_s);
  EXPECT_EQ(none.lead_in_s, 2.0);
  EXPECT_EQ(none.first_avalanche_size + none.last_avalanche_size, 0u);
  EXPECT_EQ(none.state, FlowState::Undecided);
  EXPECT_FALSE(none.state_certain);
  EXPECT_EQ(toJson(none)["state"], "undecided");
  o.arrested = true;
  const ClogStats arrested = analyseExits({}, o);
  EXPECT_EQ(arrested.state, FlowState::Clogged);
  EXPECT_TRUE(arrested.state_certain);

  const ClogStats one = analyseExits({0.5}, ClogStatsOptions{});
  EXPECT_FALSE(one.t_c_s);
  EXPECT_EQ(one.first_avalanche_size, 1u);
  EXPECT_EQ(one.state, FlowState::Undecided);
}

// n_exits == sum(avalanche_sizes) + first + last, on random sequences with and without a censored
// clog, arrest, and automatic or given t_c.
TEST(ClogStatistics, AvalancheInvariantHolds) {
  Rng rng(3);
  for (int rep = 0; rep < 40; ++rep) {
    std::vector<double> clogs(static_cast<std::size_t>(rep % 7) * 3);
    for (double& c : clogs) c = pareto(rng, 0.1, 1.2);
    const auto t = exitsWithClogs(clogs, rng, 1e-3, 1 + rep % 5);
    ClogStatsOptions o;
    o.bootstrap = 10;
    o.gof_sets = 0;
    if (rep % 2) o.t_c_s = 0.05;
    if (rep % 3 == 0) o.t_end_s = t.back() + 1.0;
    o.arrested = rep % 5 == 0;
    const ClogStats r = analyseExits(t, o);
    const std::size_t sum = std::accumulate(r.avalanche_sizes.begin(), r.avalanche_sizes.end(), std::size_t{0});
    EXPECT_EQ(r.n_exits, sum + r.first_avalanche_size + r.last_avalanche_size) << "rep " << rep;
    const std::size_t bounds = r.nClogs() + (r.censored_clog_s ? 1 : 0);
    EXPECT_EQ(r.avalanche_sizes.size(), bounds > 0 ? bounds - 1 : 0) << "rep " << rep;
  }
}

TEST(ClogStatistics, SameSeedSameOutput) {
  Rng rng(13);
  const auto t = exitsWithClogs(paretoSample(rng, 60, 0.1, 1.3), rng);
  ClogStatsOptions o;
  o.bootstrap = 200;
  o.gof_sets = 50;
  EXPECT_EQ(toJson(analyseExits(t, o)).dump(), toJson(analyseExits(t, o)).dump());
  o.seed = 99;
  EXPECT_NE(toJson(analyseExits(t, o))["alpha_ci"], toJson(analyseExits(t, ClogStatsOptions{}))["alpha_ci"]);
}

TEST(ClogStatistics, BadInputIsNamed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const ClogStatsOptions none;
  EXPECT_NE(errorOf([&] { analyseExits({}, none); }).find("exit_times is empty"), std::string::npos);
  ClogStatsOptions backwards;
  backwards.t_start_s = 1.0;
  backwards.t_end_s = 0.5;
  EXPECT_NE(errorOf([&] { analyseExits({}, backwards); }).find("t_end_s >= t_start_s"), std::string::npos);
  ClogStatsOptions no_t_c;
  no_t_c.t_start_s = 0.0;
  no_t_c.t_end_s = 1.0;
  no_t_c.t_c_s = 0.0;
  EXPECT_NE(errorOf([&] { analyseExits({}, no_t_c); }).find("t_c_s (the clog threshold t_c) must be"),
            std::string::npos);
  EXPECT_NE(errorOf([&] {
              analyseExits({0.0, 2.0, 1.0}, none);
            }).find("exit_times[2] = 1 is before exit_times[1] = 2"),
            std::string::npos);
  EXPECT_NE(errorOf([&] {
              analyseExits({-1.0, 2.0}, none);
            }).find("exit_times[0] = -1 is negative"),
            std::string::npos);
  EXPECT_NE(errorOf([&] {
              analyseExits({0.0, nan}, none);
            }).find("exit_times[1] = nan is not a finite"),
            std::string::npos);
  ClogStatsOptions o;
  o.t_c_s = 0.0;
  EXPECT_NE(errorOf([&] {
              analyseExits({0.0, 1.0}, o);
            }).find("t_c_s (the clog threshold t_c) must be finite and > 0 (got 0)"),
            std::string::npos);
  o.t_c_s = -2.0;
  EXPECT_NE(errorOf([&] { analyseExits({0.0, 1.0}, o); }).find("t_c_s"), std::string::npos);
  o = {};
  o.t_end_s = 0.5;
  EXPECT_NE(errorOf([&] {
              analyseExits({0.0, 1.0}, o);
            }).find("t_end_s = 0.5 must be finite and >= the last exit (1)"),
            std::string::npos);
  o = {};
  o.t_start_s = 0.5;
  EXPECT_NE(errorOf([&] { analyseExits({0.0, 1.0}, o); }).find("t_start_s = 0.5"), std::string::npos);
  o = {};
  o.min_tail = 1;
  EXPECT_NE(errorOf([&] { analyseExits({0.0, 1.0}, o); }).find("min_tail must be >= 2"), std::string::npos);
  o = {};
  o.bootstrap = -1;
  EXPECT_NE(errorOf([&] { analyseExits({0.0, 1.0}, o); }).find("bootstrap must be >= 0"), std::string::npos);
  EXPECT_NE(errorOf([&] {
              fitPowerLawTail({1.0, -2.0}, std::nullopt, 2);
            }).find("durations[1] = -2"),
            std::string::npos);
}

// The goodness-of-fit p-value (CSN's semi-parametric bootstrap) must also reject, not only accept:
// 10 sets of 400 clog lifetimes uniform on [1, 2] s (a hard upper end no power law has) against
// 10 sets of 400 true Pareto lifetimes (alpha 1.5), with tails of at least 100 lifetimes
// (min_tail 100). Under a true power law p is uniform, so the number of sets with p < 0.1 is
// Binomial(10, 0.1): at most 4 (P(>= 5) = 1.6e-3). Every uniform set must be rejected at
// p < 0.01. With shorter tails allowed the test loses its power: the x_min search retreats to the
// top lifetimes, where a steep power law (alpha 30-200) fits the last few percent of [1, 2] and
// the synthetic sets, whose body is resampled from the data, look as bad (what these sets gave at
// each min_tail: docs/experiment.md, "Clog statistics").
TEST(ClogStatistics, GoodnessOfFitRejectsLifetimesThatAreNoPowerLaw) {
  constexpr int kMinTail = 100;
  int rejected_uniform = 0, rejected_pareto = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    for (const bool uniform : {true, false}) {
      Rng rng(4242 + seed);
      std::vector<double> clogs = paretoSample(rng, 400, 1.0, 1.5);
      if (uniform)
        for (double& c : clogs) c = 1.0 + rng.uniform();
      ClogStatsOptions o;
      o.t_c_s = 0.05;
      o.bootstrap = 0;
      o.seed = seed;
      o.min_tail = kMinTail;
      const ClogStats r = analyseExits(exitsWithClogs(clogs, rng), o);
      ASSERT_TRUE(r.fit && r.gof_p_value) << "seed " << seed;
      std::printf("%s lifetimes, seed %llu: alpha %.2f (x_min %.3f s, n_tail %d), KS %.4f, gof p %.3f\n",
                  uniform ? "uniform" : "Pareto ", static_cast<unsigned long long>(seed), r.fit->alpha, r.fit->x_min_s,
                  r.fit->n_tail, r.fit->ks_distance, *r.gof_p_value);
      if (uniform) {
        EXPECT_LT(*r.gof_p_value, 0.01) << "seed " << seed;
      }
      (uniform ? rejected_uniform : rejected_pareto) += *r.gof_p_value < 0.1;
    }
  }
  std::printf("p < 0.1: %d of 10 uniform sets, %d of 10 Pareto sets\n", rejected_uniform, rejected_pareto);
  EXPECT_LE(rejected_pareto, 4);
}

// p_alpha_gt_1, the share of bootstrap alphas above 1, against an independent reference: the
// MLE is asymptotically normal with standard error alpha / sqrt(n_tail), so the share is about
// Phi((alpha_hat - 1) sqrt(n_tail) / alpha_hat). 150 clogs at true alpha 0.9, 1.0, 1.1 and 1.3
// (p from ~0.1 to ~1): agreement to 0.12 (the bootstrap's own noise with 1000 resamples is
// 0.016; the rest is the skew of alpha_hat's distribution at this n_tail, ~(k-1)/S being a
// scaled inverse gamma). Far from 1 (300 clogs, alpha 0.7 or 2.5) every resample falls on one
// side: exactly 0 and 1. The share is also consistent with the percentile CI: a lower end above
// 1 means fewer than 2.5% of the resamples at or below 1.
TEST(ClogStatistics, ShareOfBootstrapAlphasAboveOneMatchesTheNormalApproximation) {
  for (const double alpha : {0.9, 1.0, 1.1, 1.3}) {
    Rng rng(777 + static_cast<std::uint64_t>(alpha * 100));
    ClogStatsOptions o;
    o.t_c_s = 0.05;
    o.gof_sets = 0;
    const ClogStats r = analyseExits(exitsWithClogs(paretoSample(rng, 150, 0.1, alpha), rng), o);
    ASSERT_TRUE(r.fit && r.p_alpha_gt_1 && r.alpha_ci);
    const double a = r.fit->alpha;
    const double normal = 0.5 * std::erfc(-(a - 1.0) * std::sqrt(r.fit->n_tail) / a / std::sqrt(2.0));
    std::printf("alpha true %.2f: fit %.3f (n_tail %d), P(alpha>1) %.3f, normal approximation %.3f, CI [%.3f, %.3f]\n",
                alpha, a, r.fit->n_tail, *r.p_alpha_gt_1, normal, (*r.alpha_ci)[0], (*r.alpha_ci)[1]);
    EXPECT_NEAR(*r.p_alpha_gt_1, normal, 0.12);
    if ((*r.alpha_ci)[0] > 1) {
      EXPECT_GT(*r.p_alpha_gt_1, 0.975);
    }
    if ((*r.alpha_ci)[1] <= 1) {
      EXPECT_LT(*r.p_alpha_gt_1, 0.025);
    }
  }
  for (const double alpha : {0.7, 2.5}) {
    Rng rng(1000 + static_cast<std::uint64_t>(alpha * 10));
    ClogStatsOptions o;
    o.t_c_s = 0.05;
    o.gof_sets = 0;
    const ClogStats r = analyseExits(exitsWithClogs(paretoSample(rng, 300, 0.1, alpha), rng), o);
    ASSERT_TRUE(r.p_alpha_gt_1);
    EXPECT_EQ(*r.p_alpha_gt_1, alpha > 1 ? 1.0 : 0.0);
  }
}

// A fitted state is certain only when the whole CI lies on its side of 1. 40 clogs at alpha = 1
// put the CI across 1 for most seeds (alpha_hat +- 2 alpha_hat / sqrt(40) spans 1 for any alpha_hat
// in about [0.76, 1.46]) and not for some: over 20 seeds, each is certain exactly when its CI is on
// the side of its state, in the JSON too, and both kinds occur.
TEST(ClogStatistics, AFitIsCertainExactlyWhenItsIntervalLiesOnOneSideOfOne) {
  int straddling = 0, clear = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Rng rng(31 * seed);
    ClogStatsOptions o;
    o.t_c_s = 0.05;
    o.gof_sets = 0;
    o.bootstrap = 400;
    o.seed = seed;
    const ClogStats r = analyseExits(exitsWithClogs(paretoSample(rng, 40, 0.1, 1.0), rng), o);
    ASSERT_TRUE(r.fit && r.alpha_ci) << "seed " << seed;
    const auto [lo, hi] = *r.alpha_ci;
    EXPECT_EQ(r.state, r.fit->alpha > 1 ? FlowState::Intermittent : FlowState::Clogged) << "seed " << seed;
    EXPECT_EQ(r.state_certain, r.state == FlowState::Clogged ? hi <= 1 : lo > 1) << "seed " << seed;
    EXPECT_EQ(toJson(r)["state_certain"], r.state_certain);
    (lo < 1 && hi > 1 ? straddling : clear) += 1;
  }
  std::printf("alpha 1, 40 clogs, 20 seeds: %d CIs straddle 1, %d do not\n", straddling, clear);
  EXPECT_GE(straddling, 5);
  EXPECT_GE(clear, 1);
}

namespace {

// The tail fit by its definition (PowerLawFit), exhaustively: every distinct complete duration
// as x_min, alpha from the sum of logs over the tail, the KS distance over every event of the
// tail against the Kaplan-Meier curve; least distance wins, ties to the smaller x_min. O(N^2),
// written apart from the library's bounded search so that the two can be compared.
std::optional<PowerLawFit> exhaustiveFit(std::vector<double> u, std::vector<double> c, int min_tail) {
  std::sort(u.begin(), u.end());
  std::sort(c.begin(), c.end());
  std::optional<PowerLawFit> best;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (i > 0 && u[i] == u[i - 1]) continue;
    const double x = u[i];
    const auto k = static_cast<int>(u.size() - i);
    if (k < min_tail) break;
    std::vector<std::pair<double, bool>> tail;  // (duration, complete)
    for (std::size_t j = i; j < u.size(); ++j) tail.push_back({u[j], true});
    for (double v : c)
      if (v >= x) tail.push_back({v, false});
    std::sort(tail.begin(), tail.end());
    double sum = 0;
    for (const auto& [v, complete] : tail) sum += std::log(v / x);
    if (!(sum > 0) || tail.back().first == x) continue;
    const double alpha = (k - 1) / sum;
    double surv = 1, ks = 0;
    for (std::size_t a = 0; a < tail.size();) {
      const double v = tail[a].first;
      const double at_risk = static_cast<double>(tail.size() - a);
      int deaths = 0;
      for (; a < tail.size() && tail[a].first == v; ++a) deaths += tail[a].second ? 1 : 0;
      const double model = std::pow(v / x, -alpha);
      ks = std::max(ks, std::abs(surv - model));
      surv *= 1.0 - deaths / at_risk;
      ks = std::max(ks, std::abs(surv - model));
    }
    const bool censored_in_tail = std::any_of(tail.begin(), tail.end(), [](const auto& t) { return !t.second; });
    if (!best || ks < best->ks_distance) best = PowerLawFit{alpha, x, ks, k, censored_in_tail};
  }
  return best;
}

}  // namespace

// The library's scan (suffix sums for alpha, a bounded best-first search for the KS distance,
// candidates in a coarse comb first) must choose what the exhaustive scan chooses: the same
// x_min and tail, alpha and the KS distance to 1e-12 relative (the sums and the per-candidate
// logs round differently; 1e-12 is a thousand times their N eps at N = 3,000). Mixtures of an
// exponential body and a Pareto tail, with ties (durations rounded to 1 ms or 0.1 s) and 0 to 3
// censored clogs, from 15 to 3,000 clogs.
TEST(ClogStatistics, TheTailScanChoosesWhatTheExhaustiveScanChooses) {
  Rng rng(2024);
  int compared = 0, censored_fits = 0, tied_samples = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t n = 15 + static_cast<std::size_t>(std::pow(rng.uniform(), 2.0) * 3000);
    const double grain = trial % 3 == 0 ? 1e-3 : trial % 3 == 1 ? 0.1 : 0.0;
    const double alpha = 0.6 + 1.6 * rng.uniform();
    std::vector<double> u, c;
    for (std::size_t k = 0; k < n; ++k) {
      double v = rng.uniform() < 0.5 ? pareto(rng, 1.0, alpha) : 0.05 + exponential(rng, 0.4);
      if (grain > 0) v = std::max(grain, std::round(v / grain) * grain);
      u.push_back(v);
    }
    for (int k = trial % 4; k > 0; --k) c.push_back(pareto(rng, 0.5, alpha));
    tied_samples += std::set<double>(u.begin(), u.end()).size() < u.size() ? 1 : 0;
    const auto want = exhaustiveFit(u, c, 10);
    const auto got = fitPowerLawTail(u, c, 10);
    ASSERT_EQ(want.has_value(), got.has_value()) << "trial " << trial;
    if (!want) continue;
    ++compared;
    censored_fits += want->censored_in_tail ? 1 : 0;
    EXPECT_EQ(got->x_min_s, want->x_min_s) << "trial " << trial << ", " << n << " clogs";
    EXPECT_EQ(got->n_tail, want->n_tail) << "trial " << trial;
    EXPECT_EQ(got->censored_in_tail, want->censored_in_tail) << "trial " << trial;
    EXPECT_NEAR(got->alpha, want->alpha, 1e-12 * want->alpha) << "trial " << trial;
    EXPECT_NEAR(got->ks_distance, want->ks_distance, 1e-12) << "trial " << trial;
  }
  EXPECT_GE(compared, 55);  // the comparisons are not vacuous
  EXPECT_GE(censored_fits, 15);
  EXPECT_GE(tied_samples, 35);
}

// The refits on several threads: the resamples and the synthetic sets are drawn in order from
// one stream whatever the thread count, so the whole result is the same to the last bit,
// including a last batch that the threads do not fill (101 and 17 are prime).
TEST(ClogStatistics, TheResultsAreTheSameOnAnyNumberOfThreads) {
  Rng rng(7);
  const auto t = exitsWithClogs(paretoSample(rng, 800, 0.05, 1.4), rng);
  ClogStatsOptions o;
  o.bootstrap = 101;
  o.gof_sets = 17;
  const std::string one = toJson(analyseExits(t, o)).dump();
  for (int threads : {2, 3}) {
    o.threads = threads;
    EXPECT_EQ(toJson(analyseExits(t, o)).dump(), one) << threads << " threads";
  }
  const auto r = analyseExits(t, o);
  EXPECT_EQ(r.bootstrap_fitted, 101);  // not vacuous: every resample was fitted
  EXPECT_TRUE(r.gof_p_value.has_value());
  o.threads = 0;
  EXPECT_NE(errorOf([&] { analyseExits(t, o); }).find("threads must be >= 1"), std::string::npos);
}
