// Opt-in long validation of the experiment (ctest -L long; several minutes each), at reduced
// scale: the plate-controlled flow rate against the paper's Eq. 1, the single orifice against
// Beverloo's law, and the two ends of the phase diagram. Each prints its figures (README
// "Validation of the experiment").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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
    std::fprintf(stderr, "  [%s] t = %.4f s, exits %llu, %zu particles, %.3g p-steps/s\n", phaseName(p.phase),
                 p.sim_time_s, static_cast<unsigned long long>(p.exits), p.particles, p.particle_steps_per_s);
  };
  const JobRun r = runJob(parseJobSpec(job), options, hooks);
  EXPECT_TRUE(r.completed);
  return r.result;
}

}  // namespace

// Below U0_max the plate carries the column down as a plug, so the mass crossing z = 0 per second
// is what the bed above loses: Q = rho_p phi Lx Ly U0 (Eq. 1) with the bed's phi.
// D/dp = 5 flows continuously (the paper's Fig. 4a is for such pores). Its U0_max: the paper's
// Eq. 2 gives Fr_m = 0.059 at D/dp 5, mu_s 0.3, so Q_m = 1.04e-4 kg/s and U0_max = Q_m / 0.0207 =
// 5 mm/s; this 3 mm frame gave Q = 8.5e-5 kg/s at U0 = 5 mm/s with its pores above the outlet
// emptying (Q_m reached: U0_max ~ 4.2 mm/s). Hence U0 = 1 and 2 mm/s, a quarter and a half of it.
// At 3.5 the flow is intermittent and its Q_m, ~3.7e-5 kg/s, is below Eq. 1's already at 2 mm/s.
// The spheres cross z = 0 layer by layer and the flow through the pores comes in bursts: Q over
// 0.25 s bins ranges 0.89-1.10 x Eq. 1 at 1 mm/s, so the window must hold many layers of plate
// travel. 6 layers (1.47 s) gave 0.920, and ~0.98 in another realisation (the
// first 6 layers of a longer run, whose box is taller); 12 layers (2.93 s) gave 1.013, so 1 mm/s runs 12 layers, on two threads (results do not depend on the count): 1 h 57 min
// on 2026-12-16, a slow day here. 2 mm/s: 6 layers (0.73 s), 0.972, 52 min on one thread. The
// first 1.5 layers are the warm-up. Tolerance 5%, the issue's "a few percent".
static void expectEq1(double U0_m_per_s, double layers, int threads) {
  const double window_s = layers * 0.244e-3 / U0_m_per_s;  // dp = D / 5, D ~ 1.22 mm
  const json r = run(with(json::parse(R"({"D_over_dp": 5.0, "Lz_mm": 3, "bed_height_mm": 2})"),
                          {{"U0_m_per_s", U0_m_per_s}, {"window", {{"t_max_s", window_s}}}}),
                     threads);
  const json& f = r["flow_rate"];
  const double Q = f["Q_mean_kg_per_s"], Q1 = f["Q_eq1_kg_per_s"];
  const double plate_phi = f["plate_column_phi"].is_number() ? f["plate_column_phi"].get<double>() : -1.0;
  std::fprintf(stderr, "Eq. 1: U0 %.4f m/s: %zu exits, Q %.4g kg/s (after %.3f s), rho phi Lx Ly U0 %.4g kg/s"
               " (phi %.4f): ratio %.4f; on the plate phi %.4f; near the outlet phi %.4f;"
               " %zu re-insertions pending\n",
               U0_m_per_s, r["exits"]["count"].get<std::size_t>(), Q, f["warmup_s"].get<double>(), Q1,
               f["bed_phi"].get<double>(), Q / Q1, plate_phi, r["near_outlet"]["phi"].get<double>(),
               r["exits"]["reinsert_pending"].get<std::size_t>());
  EXPECT_NEAR(Q / Q1, 1.0, 0.05) << "U0 " << U0_m_per_s;
}

TEST(ExperimentLong, PlateControlledFlowFollowsEq1AtOneMmPerS) { expectEq1(0.001, 12.0, 2); }
TEST(ExperimentLong, PlateControlledFlowFollowsEq1AtTwoMmPerS) { expectEq1(0.002, 6.0, 1); }

// Beverloo: W = C rho_b sqrt(g) (D_o - k dp)^(5/2), so W^(2/5) is linear in D_o; the usual
// ranges are C 0.55-0.65 and k 1-3 (Nedderman). rho_b = rho_p phi with the bed's phi. Holes of
// 5-8 dp (a single orifice clogs below ~5 dp); dp = 0.49 mm (D/dp 2.5), so that the 12 x 6 mm
// box keeps the largest hole (3.9 mm) 1 mm from the walls; bed 7 mm, ~4,700 spheres.
TEST(ExperimentLong, OrificeDischargeFollowsBeverloo) {
  std::vector<double> Do, w25;
  double dp = 0.0, rho_b = 0.0;
  for (double ratio : {5.0, 6.0, 7.0, 8.0}) {
    const json r = run(with(json::parse(R"({"D_over_dp": 2.5, "Lx_mm": 12, "Lz_mm": 3, "bed_height_mm": 4,
                                            "geometry": "orifice", "window": {"t_max_s": 0.15}})"),
                            {{"Do_over_dp", ratio}}));
    dp = 1e-3 * r["dp_mm"].get<double>();
    const double W = r["flow_rate"]["Q_mean_kg_per_s"];
    rho_b = 2000.0 * r["flow_rate"]["bed_phi"].get<double>();
    Do.push_back(ratio * dp);
    w25.push_back(std::pow(W, 0.4));
    std::fprintf(stderr, "Beverloo: D_o = %.2f dp = %.3f mm: %zu exits, W %.4g kg/s, state %s\n", ratio,
                 1e3 * ratio * dp, r["exits"]["count"].get<std::size_t>(), W, r["state"].get<std::string>().c_str());
  }
  // Least squares of W^(2/5) = a (D_o - k dp): slope a = (C rho_b sqrt(g))^(2/5).
  const double n = static_cast<double>(Do.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < Do.size(); ++i) {
    sx += Do[i];
    sy += w25[i];
    sxx += Do[i] * Do[i];
    sxy += Do[i] * w25[i];
    syy += w25[i] * w25[i];
  }
  const double a = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double b = (sy - a * sx) / n;
  const double r2 = std::pow(n * sxy - sx * sy, 2) / ((n * sxx - sx * sx) * (n * syy - sy * sy));
  const double C = std::pow(a, 2.5) / (rho_b * std::sqrt(9.81));
  const double k = -b / a / dp;
  std::fprintf(stderr, "Beverloo fit: r^2 %.4f, C %.3f, k %.2f (rho_b %.0f kg/m^3)\n", r2, C, k, rho_b);
  EXPECT_GT(r2, 0.98);
  EXPECT_GT(C, 0.45);
  EXPECT_LT(C, 0.75);
  EXPECT_GT(k, 0.5);
  EXPECT_LT(k, 3.5);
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
  std::fprintf(stderr, "D/dp 7: %zu exits, %zu clogs, state %s, Fr_m %.3f\n", large["exits"]["count"].get<std::size_t>(),
               large["clogs"]["n_clogs"].get<std::size_t>(), large["state"].get<std::string>().c_str(),
               large["flow_rate"]["Fr_m"].get<double>());
  EXPECT_EQ(large["state"], "continuous");
}
