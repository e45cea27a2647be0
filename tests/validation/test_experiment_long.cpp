// Opt-in long validation of the experiment (ctest -L long; several minutes each), at reduced
// scale: the plate-controlled flow rate against the paper's Eq. 1, the single orifice against
// Beverloo's law, and the two ends of the phase diagram. Each prints its figures (docs/validation.md,
// "Validation of the experiment").
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "engine/experiment/Experiment.hpp"

using namespace poreflow::engine::experiment;
using json = nlohmann::json;

namespace {

/// `base` with `extra`'s fields set.
json with(json base, const json& extra) {
  base.update(extra);
  return base;
}

json run(const json& job, int threads = 1) {
  JobHooks hooks;
  RunOptions options;
  options.progress_every_s = 30.0;
  options.threads = threads;
  hooks.progress = [](const JobProgress& p) {
    std::fprintf(stderr, "  [%s] t = %.4f s (%.4f s flowing), exits %llu, %zu particles, %.3g p-steps/s\n",
                 phaseName(p.phase), p.sim_time_s, p.flow_time_s, static_cast<unsigned long long>(p.exits), p.particles,
                 p.particle_steps_per_s);
  };
  // This tier's bands were measured on beds filled by rounds (docs/validation.md), the default
  // then: a job that names no fill keeps them.
  json filled = job;
  if (!filled.contains("fill")) filled["fill"] = "rounds";
  const JobRun r = runJob(parseJobSpec(filled), options, hooks);
  EXPECT_TRUE(r.completed);
  return r.result;
}

}  // namespace

// Below U0_max the plate carries the column down as a plug, so the mass crossing z = 0 per second
// is what the bed above loses: Q = rho_p phi Lx Ly U0 (Eq. 1) with the bed's phi.
// D/dp = 5 flows continuously (the paper's Fig. 4a is for such pores). Its U0_max: the paper's
// Eq. 2 gives Fr_m = 0.059 at D/dp 5, mu_s 0.3, so Q_m = 1.04e-4 kg/s and U0_max = Q_m / 0.0207 =
// 5 mm/s; this 3 mm frame reaches its own Q_m below that, with its pores above the outlet
// emptying (docs/validation.md, "Eq. 1"). Hence U0 = 1 and 2 mm/s, a quarter and a half of it.
// At 3.5 the flow is intermittent and its Q_m is below Eq. 1's already at 2 mm/s.
// The spheres cross z = 0 layer by layer and the flow through the pores comes in bursts (Q over
// 0.25 s bins scatters about Eq. 1), so the window must hold many layers of plate travel: 6
// layers at 1 mm/s fell short of Eq. 1 in one realisation, 12 did not (the runs and their wall
// times: docs/validation.md), so 1 mm/s runs 12 layers, on two threads (results do not depend on
// the count), and 2 mm/s 6 layers. The first 1.5 layers are the warm-up. Tolerance 5%, the
// issue's "a few percent".
static void expectEq1(double U0_m_per_s, double layers, int threads) {
  const double window_s = layers * 0.244e-3 / U0_m_per_s;  // dp = D / 5, D ~ 1.22 mm
  const json r = run(with(json::parse(R"({"D_over_dp": 5.0, "Lz_mm": 3, "bed_height_mm": 2})"),
                          {{"U0_m_per_s", U0_m_per_s}, {"window", {{"t_max_s", window_s}}}}),
                     threads);
  const json& f = r["flow_rate"];
  const double Q = f["Q_mean_kg_per_s"], Q1 = f["Q_eq1_kg_per_s"];
  const double plate_phi = f["plate_column_phi"].is_number() ? f["plate_column_phi"].get<double>() : -1.0;
  std::fprintf(stderr,
               "Eq. 1: U0 %.4f m/s: %zu exits, Q %.4g kg/s (after %.3f s), rho phi Lx Ly U0 %.4g kg/s"
               " (phi %.4f): ratio %.4f; on the plate phi %.4f; near the outlet phi %.4f;"
               " %zu re-insertions pending\n",
               U0_m_per_s, r["exits"]["count"].get<std::size_t>(), Q, f["warmup_s"].get<double>(), Q1,
               f["bed_phi"].get<double>(), Q / Q1, plate_phi, r["near_outlet"]["phi"].get<double>(),
               r["exits"]["reinsert_pending"].get<std::size_t>());
  EXPECT_NEAR(Q / Q1, 1.0, 0.05) << "U0 " << U0_m_per_s;
}

TEST(ExperimentLong, PlateControlledFlowFollowsEq1AtOneMmPerS) { expectEq1(0.001, 12.0, 2); }
TEST(ExperimentLong, PlateControlledFlowFollowsEq1AtTwoMmPerS) { expectEq1(0.002, 6.0, 1); }

// Beverloo: W = C rho_b sqrt(g) (D_o - k dp)^(5/2); the usual ranges are C 0.55-0.65 and k 1-3
// (Nedderman). rho_b = rho_p phi with the bed's phi. The exponent is the law's content, and over a
// narrow range of holes W^(2/5) is as straight for W ~ D_o^3 with another k (an earlier version
// of this test, holes of 5-8 dp: docs/validation.md), so the exponent is also fitted with k
// free: in w = W / (rho_b sqrt(g) dp^(5/2)) =
// C (D_o/dp - k)^n, by least squares in ln w, each k on a grid with ln C and n solved exactly.
// Holes of 6-16 dp, where a single orifice rarely clogs. Each hole has its own box, 2.5 D_o (at
// least 20 dp) square, bed 1.5 D_o + 4 dp above the plate, so the walls and the periodic images
// stand at the same distance in units of D_o; the frame built for D makes dp differ between the
// boxes, which the dp^(5/2) in w takes out. Windows long enough for thousands of exits after
// the warm-up (0.2 of the window, at least 40 ms: the release's transient).
// What the fit of W alone can tell (docs/validation.md, "Beverloo"): the points scatter about
// the fit by more than their counting noise, and the free fit's standard error in n is then too
// large to tell 5/2 from 3. It asserts n within two of its standard errors of 5/2, and the
// classical fit at n = 5/2.
// What tells them apart is the speed through the hole (orifice_profile, from the exits): the 5/2
// is the area's 2 and the free-fall arch's 1/2, v0 ~ sqrt(g D_o) at the hole's centre, with no k
// to trade against it (Janda, Zuriguel and Maza, PRL 108, 248001, 2012; in 3-D, Rubio-Largo et
// al., PRL 114, 238002, 2015). A D_o^3 law with self-similar profiles needs v0 ~ D_o. So the test
// fits v0 ~ D_o^m without an offset and asserts m within 0.1 of 1/2 (a fifth of the way to 1),
// with a standard error below 0.05.
namespace {

struct BeverlooPoint {
  double Do_over_dp, w;
  double v0_m_per_s, Do_m;  ///< the speed at the hole's centre (r < D_o / 8), the hole
};

/// The least-squares line y = slope x + intercept through (x, y), with its r^2, residual and the
/// slope's standard error.
struct LineFit {
  double slope, intercept, r2, rss, slope_se;
};
LineFit fitLine(const std::vector<std::pair<double, double>>& xy) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  const double m = static_cast<double>(xy.size());
  for (const auto& [x, y] : xy) sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
  const double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
  const double intercept = (sy - slope * sx) / m;
  double rss = 0;
  for (const auto& [x, y] : xy) rss += std::pow(y - intercept - slope * x, 2);
  const double r2 = std::pow(m * sxy - sx * sy, 2) / ((m * sxx - sx * sx) * (m * syy - sy * sy));
  const double slope_se = m > 2 ? std::sqrt(rss / (m - 2) / (sxx - sx * sx / m)) : 0.0;
  return {slope, intercept, r2, rss, slope_se};
}

/// The free-exponent fit of ln w = ln C + n ln(x - k): {n, k, C, standard error of n}.
std::array<double, 4> fitBeverloo(const std::vector<BeverlooPoint>& pts) {
  std::array<double, 4> best{0, 0, 0, 0};
  double best_rss = 1e300;
  const auto logLogAt = [&](double k) {
    std::vector<std::pair<double, double>> xy;
    for (const auto& p : pts) xy.emplace_back(std::log(p.Do_over_dp - k), std::log(p.w));
    return fitLine(xy);
  };
  for (double k = 0.0; k < pts.front().Do_over_dp - 0.5; k += 1e-3) {
    const LineFit f = logLogAt(k);
    if (f.rss < best_rss) best_rss = f.rss, best = {f.slope, k, std::exp(f.intercept), 0.0};
  }
  // The standard error of n from the Jacobian of (ln C, n, k) at the fit, s^2 = RSS / (m - 3).
  const double n = best[0], k = best[1];
  double J[3][3] = {};
  for (const auto& p : pts) {
    const double g[3] = {1.0, std::log(p.Do_over_dp - k), -n / (p.Do_over_dp - k)};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) J[a][b] += g[a] * g[b];
  }
  const double det = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                     J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                     J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
  const double inv_nn = (J[0][0] * J[2][2] - J[0][2] * J[2][0]) / det;
  best[3] = std::sqrt(best_rss / static_cast<double>(pts.size() - 3) * inv_nn);
  return best;
}

}  // namespace

TEST(ExperimentLong, OrificeDischargeFollowsBeverloosExponent) {
  std::vector<BeverlooPoint> pts;
  for (const auto& [x, t_max_s] :
       std::vector<std::pair<double, double>>{{6, 0.8}, {8, 0.4}, {10, 0.25}, {13, 0.2}, {16, 0.2}}) {
    const double dp_mm = 0.489;  // the default frame's D over 2.5, to size the box
    const double L_mm = std::round(10.0 * std::max(2.5 * x, 20.0) * dp_mm) / 10.0;
    const double bed_mm = std::round(10.0 * ((1.5 * x + 4.0) * dp_mm - 3.0)) / 10.0;
    const json r = run({{"D_over_dp", 2.5},
                        {"geometry", "orifice"},
                        {"Do_over_dp", x},
                        {"Lx_mm", L_mm},
                        {"Ly_mm", L_mm},
                        {"Lz_mm", 3},
                        {"bed_height_mm", bed_mm},
                        {"window", {{"t_max_s", t_max_s}}}});
    const double dp = 1e-3 * r["dp_mm"].get<double>();
    const double W = r["flow_rate"]["Q_mean_kg_per_s"];
    const double phi = r["flow_rate"]["bed_phi"];
    const json& o = r["orifice_profile"];
    pts.push_back({x, W / (2000.0 * phi * std::sqrt(9.81) * std::pow(dp, 2.5)), o["v0_m_per_s"], x * dp});
    std::fprintf(stderr,
                 "Beverloo: D_o = %g dp = %.3f mm in %.1f mm: %zu exits, %zu clogs, W %.4g kg/s, phi %.4f, "
                 "w %.4g, re-insertions pending %zu\n",
                 x, 1e3 * x * dp, L_mm, r["exits"]["count"].get<std::size_t>(),
                 r["clogs"]["n_clogs"].get<std::size_t>(), W, phi, pts.back().w,
                 r["exits"]["reinsert_pending"].get<std::size_t>());
    std::fprintf(stderr,
                 "  at the hole: v0 %.4f m/s = %.3f sqrt(g D_o), phi0 %.4f; W / (rho_p v0 pi R_o^2) %.4f;"
                 " %zu exits not downward\n",
                 pts.back().v0_m_per_s, o["v0_over_sqrt_g_Do"].get<double>(), o["phi0"].get<double>(),
                 W / (2000.0 * pts.back().v0_m_per_s * M_PI / 4.0 * std::pow(x * dp, 2)),
                 o["exits_not_downward"].get<std::size_t>());
    for (const json& b : o["bins"])
      std::fprintf(stderr, "    r/R_o %.2f-%.2f: %zu exits, v_z %.4f m/s, phi %.4f\n", b["r_over_R_o"][0].get<double>(),
                   b["r_over_R_o"][1].get<double>(), b["exits"].get<std::size_t>(),
                   b["v_z_m_per_s"].is_number() ? b["v_z_m_per_s"].get<double>() : 0.0, b["phi"].get<double>());
  }
  const auto [n, k, C, n_se] = fitBeverloo(pts);
  std::fprintf(stderr, "Beverloo, exponent free: n %.3f +- %.3f, k %.2f, C %.3f\n", n, n_se, k, C);
  const double n_local = std::log(pts[4].w / pts[3].w) / std::log(16.0 / 13.0);
  std::fprintf(stderr, "  local exponent d ln W / d ln D_o between 13 and 16 dp: %.3f\n", n_local);
  std::fprintf(stderr, "  n = 3 lies %.1f standard errors from the fit\n", std::abs(3.0 - n) / n_se);
  EXPECT_LT(std::abs(n - 2.5), 2.0 * n_se);
  EXPECT_LT(n_se, 0.5);  // a fit that constrains the exponent at all
  // The classical check at n = 5/2: w^(2/5) against D_o/dp is a line, slope C^(2/5), zero at k.
  std::vector<std::pair<double, double>> xy;
  for (const auto& p : pts) xy.emplace_back(p.Do_over_dp, std::pow(p.w, 0.4));
  const LineFit f = fitLine(xy);
  const double r2 = f.r2, C52 = std::pow(f.slope, 2.5), k52 = -f.intercept / f.slope;
  std::fprintf(stderr, "Beverloo at n = 5/2: r^2 %.4f, C %.3f, k %.2f\n", r2, C52, k52);
  EXPECT_GT(r2, 0.99);
  EXPECT_GT(C52, 0.45);
  EXPECT_LT(C52, 0.75);
  EXPECT_GT(k52, 0.5);
  EXPECT_LT(k52, 3.5);
  // The speed at the centre: ln v0 = m ln D_o + ln(gamma^(1/2) g^(1/2)), least squares.
  std::vector<std::pair<double, double>> lv;
  for (const auto& p : pts) lv.emplace_back(std::log(p.Do_m), std::log(p.v0_m_per_s));
  const LineFit fv = fitLine(lv);
  const double m_se = fv.slope_se;
  double gamma = 0.0;
  for (const auto& p : pts) gamma += p.v0_m_per_s * p.v0_m_per_s / (9.81 * p.Do_m) / static_cast<double>(pts.size());
  std::fprintf(stderr, "Speed at the hole's centre: v0 ~ D_o^m, m %.3f +- %.3f (r^2 %.4f); mean v0^2 / (g D_o) %.3f\n",
               fv.slope, m_se, fv.r2, gamma);
  EXPECT_NEAR(fv.slope, 0.5, 0.1);
  EXPECT_LT(m_se, 0.05);  // a fit that tells 1/2 from 1 by ten standard errors
}

// The two ends of the phase diagram at reduced scale: pores of 2 dp arrest the bed; pores of 7 dp
// let it flow without a clog.
TEST(ExperimentLong, SmallPoresArrestLargePoresFlow) {
  const json small = run(json::parse(R"({"D_over_dp": 2.0, "Lz_mm": 3, "bed_height_mm": 3,
                                         "window": {"t_max_s": 2.0, "arrest_s": 0.2, "arrest_ke_ratio": 1e-4}})"));
  std::fprintf(stderr, "D/dp 2: %zu exits, ended by %s, state %s\n", small["exits"]["count"].get<std::size_t>(),
               small["window"]["ended_by"].get<std::string>().c_str(), small["state"].get<std::string>().c_str());
  EXPECT_EQ(small["window"]["ended_by"], "arrest");
  EXPECT_EQ(small["state"], "clogged");
  const json large = run(json::parse(R"({"D_over_dp": 7.0, "Lz_mm": 3, "bed_height_mm": 2,
                                         "window": {"t_max_s": 0.08}})"));
  std::fprintf(stderr, "D/dp 7: %zu exits, %zu clogs, state %s, Fr_m %.3f\n",
               large["exits"]["count"].get<std::size_t>(), large["clogs"]["n_clogs"].get<std::size_t>(),
               large["state"].get<std::string>().c_str(), large["flow_rate"]["Fr_m"].get<double>());
  EXPECT_EQ(large["state"], "continuous");
}
