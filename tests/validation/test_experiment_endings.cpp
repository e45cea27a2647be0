// The two endings of a window other than t_max, each on a small real job: an arrest (pores too
// small for the spheres, D/dp = 2) and a target number of clogs (a single orifice of 6 dp, which
// clogs within tens of milliseconds), the orifice's discharge against Beverloo's law and its
// profile across the hole.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/JsonSchema.hpp"

using namespace poreflow::engine::experiment;
using json = nlohmann::json;

namespace {
void expectValid(const json& result) {
  const auto problems = schemaViolations(json::parse(resultSchemaText()), result);
  EXPECT_TRUE(problems.empty()) << (problems.empty() ? "" : problems.front());
}
}  // namespace

// D/dp = 2 under a 2 mm bed (~430 spheres): a few tens exit, then the pores arch and the bed
// comes to rest. The window ends by arrest (no exit for arrest_s, the bed at rest) long before
// t_max, and the state is clogged.
TEST(ExperimentEndings, SmallPoresEndByArrest) {
  const JobRun r = runJob(parseJobSpec(json::parse(R"({"D_over_dp": 2.0, "Lz_mm": 3, "bed_height_mm": 2,
                                                       "window": {"t_max_s": 1.0, "arrest_s": 0.02}})")),
                          RunOptions{}, JobHooks{});
  ASSERT_TRUE(r.completed);
  const json& w = r.result["window"];
  EXPECT_EQ(w["ended_by"], "arrest");
  EXPECT_LT(w["t_end_s"].get<double>(), 0.5);
  const auto times = r.series["exit_times_s"].get<std::vector<double>>();
  ASSERT_FALSE(times.empty());
  EXPECT_LT(times.size(), r.result["particles"].get<std::size_t>() / 4);
  // Arrest means no exit for arrest_s before the end.
  EXPECT_GT(w["t_end_s"].get<double>() - times.back(), 0.02);
  EXPECT_TRUE(r.result["clogs"]["arrested"].get<bool>());
  EXPECT_EQ(r.result["state"], "clogged");
  EXPECT_TRUE(r.series["arrested"].get<bool>());
  expectValid(r.result);
}

// An orifice of D_o = 6 dp in a plate at z = 0 under a 4 mm bed, stopped at the first clog that
// ends. Its discharge before that clog against Beverloo's W = C rho_b sqrt(g) (D_o - k dp)^(5/2):
// with C = 0.58 and k = 1.5; the published C (0.55-0.65) and k (1.2-2.9) put W between 0.37 and
// 1.32 of that at 6 dp, so [0.3, 1.4] admits every published fit and refuses a plate without its
// hole (no flow) or a bottom left open (W of the whole 18 mm^2 box, > 5x). Filled by rounds, as
// measured: its first avalanche is a few dozen exits, and the growth's denser bed gave 25 exits at
// W 1.48 of the fit (a sample that small says little about the law).
TEST(ExperimentEndings, AnOrificeJobEndsAtItsTargetClogsAndDischargesAsBeverloo) {
  const JobRun r =
      runJob(parseJobSpec(json::parse(R"({"D_over_dp": 3.5, "Lz_mm": 3, "bed_height_mm": 4, "fill": "rounds",
                                                       "geometry": "orifice", "Do_over_dp": 6,
                                                       "window": {"t_max_s": 0.3, "target_clogs": 1}})")),
             RunOptions{}, JobHooks{});
  ASSERT_TRUE(r.completed);
  const json& res = r.result;
  EXPECT_EQ(res["window"]["ended_by"], "target_clogs");
  const double t_end = res["window"]["t_end_s"];
  EXPECT_LT(t_end, 0.3);
  const json& c = res["clogs"];
  ASSERT_GE(c["n_clogs"].get<std::size_t>(), 1u);
  const auto durations = c["clog_durations_s"].get<std::vector<double>>();
  EXPECT_GE(*std::min_element(durations.begin(), durations.end()), c["t_c_s"].get<double>());
  EXPECT_FALSE(c["arrested"].get<bool>());
  expectValid(res);

  // The first avalanche: from the release to the first clog, at a steady rate after ~5 ms.
  const auto times = r.series["exit_times_s"].get<std::vector<double>>();
  const std::size_t first = c["first_avalanche_size"];
  ASSERT_GT(first, 20u);
  const double dp_m = 1e-3 * res["dp_mm"].get<double>();
  const double mass_kg = 2000.0 * M_PI / 6.0 * std::pow(dp_m, 3);
  const double t0 = times[first / 5], t1 = times[first - 1];
  const double W = static_cast<double>(first - 1 - first / 5) * mass_kg / (t1 - t0);
  const double rho_b = 2000.0 * res["flow_rate"]["bed_phi"].get<double>();
  const double beverloo = 0.58 * rho_b * std::sqrt(9.81) * std::pow(6.0 * dp_m - 1.5 * dp_m, 2.5);
  std::fprintf(stderr, "orifice 6 dp: %zu exits before the first clog, W %.3g kg/s, Beverloo %.3g kg/s (%.2f)\n", first,
               W, beverloo, W / beverloo);
  EXPECT_GT(W / beverloo, 0.3);
  EXPECT_LT(W / beverloo, 1.4);

  // The profile across the hole counts every exit after the warm-up in one of its annuli. Free fall
  // from an arch between D_o/10 and D_o above the outlet gives v0 / sqrt(g D_o) between 0.45 and
  // 1.41 (a bed at rest gives 0; free fall from the bed's top, 4 mm, gives 2); the flow dilates
  // through the hole, so phi0 lies below the bed's phi.
  const json& o = res["orifice_profile"];
  const double warmup = res["flow_rate"]["warmup_s"];
  const auto after = static_cast<std::size_t>(times.end() - std::lower_bound(times.begin(), times.end(), warmup));
  std::size_t binned = 0;
  for (const json& b : o["bins"]) binned += b["exits"].get<std::size_t>();
  EXPECT_EQ(binned, after);
  const double v0_ratio = o["v0_over_sqrt_g_Do"], phi0 = o["phi0"];
  std::fprintf(stderr, "  at the hole's centre: v0 %.3f sqrt(g D_o), phi0 %.3f (bed %.3f); %zu exits not downward\n",
               v0_ratio, phi0, res["flow_rate"]["bed_phi"].get<double>(), o["exits_not_downward"].get<std::size_t>());
  EXPECT_GT(v0_ratio, 0.45);
  EXPECT_LT(v0_ratio, 1.41);
  EXPECT_GT(phi0, 0.1);
  EXPECT_LT(phi0, res["flow_rate"]["bed_phi"].get<double>());
  EXPECT_LE(o["exits_not_downward"].get<std::size_t>(), after / 20);
}
