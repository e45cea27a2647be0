// The result document (engine/experiment/ResultDocument.hpp) from synthetic measurements, where
// the answers are known by construction: the flow-rate block with a plate speed (Eq. 1, the
// warm-up that skips the layer ordered against the plate, the plate column's phi) and open
// (Q_m, Fr_m), the orifice's profiles, and the schema.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "engine/experiment/JobSpec.hpp"
#include "engine/experiment/JsonSchema.hpp"
#include "engine/experiment/OrificeProfile.hpp"
#include "engine/experiment/ResultDocument.hpp"

using namespace poreflow::engine::experiment;
using json = nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Exits every 1/rate s from t0 on, over a window of T s, a bed of phi 0.57 over 10 samples.
Measurements steadyExits(double rate_per_s, double t0_s, double T_s) {
  Measurements m;
  for (double t = t0_s; t < T_s; t += 1.0 / rate_per_s) {
    m.exit_times_s.push_back(t);
    m.exit_ids.push_back(static_cast<unsigned>(m.exit_ids.size()));
  }
  m.bed_phi_sum = 5.7;
  m.bed_phi_samples = 10;
  return m;
}

ResultInputs inputsFor(const JobSpec& spec, const Measurements& m, double T_s) {
  ResultInputs in;
  in.spec = &spec;
  in.measurements = &m;
  in.frame_info = {{"cells", 54}, {"struts", 624}, {"V_F_mm3", 2.36}, {"D_mm", 1.22}};
  in.D_m = 1.22e-3;
  in.dp_m = in.D_m / spec.D_over_dp;
  in.particle_mass_kg = spec.rho_p_kg_m3 * kPi * std::pow(in.dp_m, 3) / 6.0;
  in.particles = 6645;
  in.dt_s = 1.9e-6;
  in.window_s = T_s;
  in.ended_by = "t_max";
  in.near_outlet_height_m = 2.0 * in.D_m;
  in.wall_s = 1.0;
  in.particle_steps = 1e6;
  in.version = "test";
  return in;
}

}  // namespace

// A bed thinner than the 4 dp its slab leaves out was never measured: its phi, and Eq. 1's Q with
// it, are null, not 0 (as a near-outlet slab never sampled is); the document still validates.
TEST(ResultDocument, AMeasuringRegionNeverSampledIsNullNotZero) {
  const JobSpec spec = parseJobSpec({{"D_over_dp", 2.0}, {"Lz_mm", 3}, {"bed_height_mm", 2}, {"U0_m_per_s", 0.001}});
  Measurements m = steadyExits(2000.0, 0.0, 1.0);
  m.bed_phi_sum = 0;
  m.bed_phi_samples = 0;
  const json r = buildResultDocument(inputsFor(spec, m, 1.0));
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r).empty()) << r["flow_rate"].dump();
  EXPECT_TRUE(r["flow_rate"]["bed_phi"].is_null());
  EXPECT_TRUE(r["flow_rate"]["Q_eq1_kg_per_s"].is_null());
  EXPECT_EQ(r["near_outlet"]["samples"], 0);
  EXPECT_TRUE(r["near_outlet"]["phi"].is_null());
}

// With a plate speed the warm-up is the plate's 1.5 dp of travel (the layer ordered against the
// plate), Q counts the exits after it, and Eq. 1 is rho_p phi Lx Ly U0 with the bed's mean phi.
TEST(ResultDocument, PlateSpeedWarmUpSkipsTheOrderedLayerAndEq1UsesTheBedsPhi) {
  const JobSpec spec =
      parseJobSpec({{"D_over_dp", 5.0}, {"Lz_mm", 3}, {"U0_m_per_s", 0.001}, {"window", {{"t_max_s", 1.5}}}});
  const double T = 1.5, rate = 2000.0;
  Measurements m = steadyExits(rate, 0.0, T);
  m.plate_column_phi_sum = 2.6;  // 5 samples of the column on the plate
  m.plate_column_phi_samples = 5;
  const ResultInputs in = inputsFor(spec, m, T);
  const json r = buildResultDocument(in);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r).empty());
  const json& f = r["flow_rate"];
  const double warmup = 1.5 * in.dp_m / 0.001;  // 0.366 s, more than min(0.1, T/5)
  EXPECT_NEAR(f["warmup_s"].get<double>(), warmup, 1e-12);
  // One exit of slack: the count after the warm-up is a whole number.
  EXPECT_NEAR(f["Q_mean_kg_per_s"].get<double>(), rate * in.particle_mass_kg, in.particle_mass_kg / (T - warmup));
  EXPECT_NEAR(f["bed_phi"].get<double>(), 0.57, 1e-12);
  EXPECT_NEAR(f["plate_column_phi"].get<double>(), 0.52, 1e-12);
  EXPECT_NEAR(f["Q_eq1_kg_per_s"].get<double>(), 2000.0 * 0.57 * 6e-3 * 3e-3 * 0.001, 1e-15);
  EXPECT_TRUE(f["Q_m_kg_per_s"].is_null());
  EXPECT_TRUE(f["Fr_m"].is_null());

  // A window shorter than two warm-ups keeps half of itself.
  const JobSpec slow =
      parseJobSpec({{"D_over_dp", 5.0}, {"Lz_mm", 3}, {"U0_m_per_s", 0.0002}, {"window", {{"t_max_s", 1.5}}}});
  const json rs = buildResultDocument(inputsFor(slow, m, T));
  EXPECT_NEAR(rs["flow_rate"]["warmup_s"].get<double>(), 0.75, 1e-12);
  // No sample of the column (the plate never went a slab of dp below the outlet): null.
  m.plate_column_phi_samples = 0;
  EXPECT_TRUE(buildResultDocument(inputsFor(slow, m, T))["flow_rate"]["plate_column_phi"].is_null());
}

// Open: warm-up min(0.1 s, T/5); Q_m is the mean rate after it, Fr_m = Q_m / (S_P rho_p sqrt(g dp)).
TEST(ResultDocument, OpenPlateGivesQmAndFroude) {
  const JobSpec spec = parseJobSpec({{"D_over_dp", 5.0}, {"Lz_mm", 3}, {"window", {{"t_max_s", 0.2}}}});
  const double T = 0.2, rate = 5000.0;
  const Measurements m = steadyExits(rate, 0.01, T);
  const ResultInputs in = inputsFor(spec, m, T);
  const json r = buildResultDocument(in);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r).empty());
  const json& f = r["flow_rate"];
  EXPECT_NEAR(f["warmup_s"].get<double>(), 0.04, 1e-12);
  const double Q_m = f["Q_m_kg_per_s"];
  EXPECT_NEAR(Q_m, rate * in.particle_mass_kg, in.particle_mass_kg / (T - 0.04));
  EXPECT_NEAR(f["Fr_m"].get<double>(), Q_m / (18e-6 * 2000.0 * std::sqrt(9.81 * in.dp_m)), 1e-12);
  EXPECT_EQ(f["U0_m_per_s"], "open");
  EXPECT_TRUE(f["Q_eq1_kg_per_s"].is_null());
  EXPECT_TRUE(f["plate_column_phi"].is_null());
}

// A window without a single exit (a short window, or pores that never let a sphere through) is
// a result, not an error: exits 0, Q 0, state undecided, or clogged when the run ended arrested.
TEST(ResultDocument, AWindowWithoutExitsIsAResult) {
  const JobSpec spec = parseJobSpec({{"D_over_dp", 2.0}, {"Lz_mm", 3}, {"window", {{"t_max_s", 0.005}}}});
  Measurements m;
  m.bed_phi_sum = 5.7;
  m.bed_phi_samples = 10;
  ResultInputs in = inputsFor(spec, m, 0.005);
  const json r = buildResultDocument(in);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r).empty()) << r.dump(1);
  EXPECT_EQ(r["exits"]["count"], 0);
  EXPECT_EQ(r["flow_rate"]["Q_mean_kg_per_s"], 0.0);
  EXPECT_EQ(r["clogs"]["state"], "undecided");
  EXPECT_EQ(r["clogs"]["n_clogs"], 0);
  in.arrested = true;
  in.ended_by = "arrest";
  const json a = buildResultDocument(in);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), a).empty()) << a.dump(1);
  EXPECT_EQ(a["clogs"]["state"], "clogged");
}

// The kinetic energy after each clog (Fig. 3c) from a KE series built to decay as
// exp(-lag / tau) from each clog's start, tau 20 ms for a 0.25 s clog and 40 ms for a 30 ms one:
// each lag's ratio is the mean of exp(-lag / tau) over the clogs still blocked at that lag. The
// samples are 0.5 ms apart, so linear interpolation errs by at most h^2 / (8 tau^2) < 1e-4.
TEST(ResultDocument, KineticEnergyAfterAClogIsTheMeanDecayOverTheClogsStillBlocked) {
  const JobSpec spec =
      parseJobSpec({{"D_over_dp", 5.0}, {"Lz_mm", 3}, {"t_c_s", 0.01}, {"window", {{"t_max_s", 0.6}}}});
  const double T = 0.6, E0 = 1e-9, rate = 1000.0;
  struct Clog {
    double start, duration, tau;
  };
  std::vector<Clog> clogs;
  Measurements m;
  auto flow = [&](double from, double to) {
    for (double t = from; t < to - 1e-12; t += 1.0 / rate) m.exit_times_s.push_back(t);
  };
  flow(0.0, 0.1);
  clogs.push_back({m.exit_times_s.back(), 0.25, 0.02});
  flow(clogs[0].start + 0.25, 0.45);
  clogs.push_back({m.exit_times_s.back(), 0.03, 0.04});
  flow(clogs[1].start + 0.03, T);
  for (unsigned k = 0; k < m.exit_times_s.size(); ++k) m.exit_ids.push_back(k);
  for (double t = 0.0; t <= T + 1e-12; t += 0.0005) {
    double e = E0;
    for (const Clog& c : clogs)
      if (t >= c.start && t <= c.start + c.duration) e = E0 * std::exp(-(t - c.start) / c.tau);
    m.ke_times_s.push_back(t);
    m.ke_mean_J.push_back(e);
  }
  m.bed_phi_sum = 0.57;
  m.bed_phi_samples = 1;
  const json r = buildResultDocument(inputsFor(spec, m, T));
  ASSERT_EQ(r["clogs"]["n_clogs"], 2);
  const json& decay = r["ke_after_clog"];
  std::size_t checked = 0;
  for (const double lag : kKeLags_s) {
    double sum = 0.0;
    int blocked = 0;
    for (const Clog& c : clogs)
      if (lag <= c.duration) sum += std::exp(-lag / c.tau), ++blocked;
    const auto it = std::find_if(decay.begin(), decay.end(), [&](const json& d) { return d["lag_s"] == lag; });
    if (blocked == 0) {
      EXPECT_EQ(it, decay.end()) << "lag " << lag << " is longer than every clog";
      continue;
    }
    ASSERT_NE(it, decay.end()) << "lag " << lag;
    EXPECT_EQ((*it)["clogs"], blocked) << "lag " << lag;
    EXPECT_NEAR((*it)["mean_ke_ratio"].get<double>(), sum / blocked, 2e-4) << "lag " << lag;
    ++checked;
  }
  EXPECT_EQ(checked, 9u);  // lags 0 to 0.2 s
}

// The orifice's profiles from the exits, on a hole of R_o = 1 cm crossed for T = 0.5 s by spheres
// of V_p = 1e-10 m^3 whose number density n and speed are set per annulus (four of width R_o/4).
// An annulus of area A holding n spheres per m^3 at speed v sees n v A T crossings, so the profile
// must give back phi = V_p n, and with two populations in one annulus (n1 at v1, n2 at v2) the
// density-weighted speed (n1 v1 + n2 v2) / (n1 + n2), not the crossing-weighted mean. Exits before
// the window and a crossing that moves up are left out of v_z and phi.
TEST(ResultDocument, OrificeProfileGivesBackTheDensityAndSpeedOfEachAnnulus) {
  const double R = 1e-2, T = 0.5, V_p = 1e-10, t0 = 0.1;
  std::vector<double> t, vz, r;
  const auto crossings = [&](double r_lo, double r_hi, double n_per_m3, double v) {
    const double A = kPi * (r_hi * r_hi - r_lo * r_lo);
    const long count = std::lround(n_per_m3 * v * A * T);
    for (long k = 0; k < count; ++k) {
      const double at = (static_cast<double>(k) + 0.5) / static_cast<double>(count);
      t.push_back(t0 + T * at);
      vz.push_back(v);
      r.push_back(r_lo + (r_hi - r_lo) * at);
    }
  };
  crossings(0.0, 0.25 * R, 5e9, 0.2);   // phi 0.5
  crossings(0.0, 0.25 * R, 1e9, 0.05);  // and a slow population: phi 0.6 in all
  crossings(0.25 * R, 0.5 * R, 4e9, 0.15);
  crossings(0.75 * R, R, 2e9, 0.1);
  t.push_back(0.05), vz.push_back(0.3), r.push_back(0.1 * R);   // before the window
  t.push_back(0.3), vz.push_back(-0.01), r.push_back(0.6 * R);  // moving up at the step's end
  const OrificeProfileResult p = orificeProfile(t, vz, r, t0, T, R, V_p, 4);
  ASSERT_EQ(p.bins.size(), 4u);
  EXPECT_EQ(p.exits_not_downward, 1u);
  // Whole-number counts: each population's count is rounded, ~0.1% here.
  EXPECT_NEAR(p.bins[0].phi, 0.6, 2e-3);
  ASSERT_TRUE(p.bins[0].v_z_m_per_s);
  EXPECT_NEAR(*p.bins[0].v_z_m_per_s, (5e9 * 0.2 + 1e9 * 0.05) / 6e9, 1e-3);
  EXPECT_NEAR(p.bins[1].phi, 0.4, 2e-3);
  EXPECT_NEAR(*p.bins[1].v_z_m_per_s, 0.15, 1e-12);
  EXPECT_EQ(p.bins[2].exits, 1u);
  EXPECT_FALSE(p.bins[2].v_z_m_per_s);
  EXPECT_EQ(p.bins[2].phi, 0.0);
  EXPECT_NEAR(p.bins[3].phi, 0.2, 2e-3);
  EXPECT_DOUBLE_EQ(p.bins[3].r_lo_over_R, 0.75);
  // A centre on the rim itself (r = R_o) belongs to the outermost annulus.
  const OrificeProfileResult rim = orificeProfile({0.2}, {0.1}, {R}, t0, T, R, V_p, 4);
  EXPECT_EQ(rim.bins[3].exits, 1u);
}

// In the document: present for an orifice job with the per-exit lists (v0 and phi0 from the
// innermost annulus, v0 / sqrt(g D_o)), valid under the schema, its lists in the series; absent for a frame job and
// when the lists do not match the exits (a job resumed from an older checkpoint).
TEST(ResultDocument, OrificeJobsCarryTheirProfile) {
  const JobSpec spec = parseJobSpec({{"D_over_dp", 2.5},
                                     {"Lz_mm", 3},
                                     {"geometry", "orifice"},
                                     {"Do_over_dp", 6},
                                     {"Lx_mm", 10},
                                     {"Ly_mm", 10},
                                     {"window", {{"t_max_s", 0.3}}}});
  const double T = 0.3;
  Measurements m = steadyExits(4000.0, 0.0, T);
  ResultInputs in = inputsFor(spec, m, T);
  const double R_o = 3.0 * in.dp_m;
  for (std::size_t k = 0; k < m.exit_times_s.size(); ++k) {
    m.exit_vz_m_per_s.push_back(0.12);
    m.exit_r_m.push_back(R_o * std::sqrt((static_cast<double>(k % 97) + 0.5) / 97.0));  // uniform over the area
  }
  const json r = buildResultDocument(in);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r).empty()) << r.dump(1);
  ASSERT_TRUE(r.contains("orifice_profile"));
  const json& o = r["orifice_profile"];
  EXPECT_NEAR(o["R_o_mm"].get<double>(), 1e3 * R_o, 1e-12);
  EXPECT_NEAR(o["v0_m_per_s"].get<double>(), 0.12, 1e-12);
  EXPECT_NEAR(o["v0_over_sqrt_g_Do"].get<double>(), 0.12 / std::sqrt(9.81 * 2.0 * R_o), 1e-9);
  // Uniform: phi = V_p rate / (pi R_o^2 v) in every annulus, to 2% (the 97-point sampling).
  const double V_p = kPi / 6.0 * std::pow(in.dp_m, 3);
  const double phi = V_p * 4000.0 / (kPi * R_o * R_o * 0.12);
  EXPECT_NEAR(o["phi0"].get<double>(), phi, phi / 50.0);
  EXPECT_NEAR(o["bins"][3]["phi"].get<double>(), phi, phi / 50.0);
  // The series carries the lists, for profiles of other annuli.
  EXPECT_EQ(buildSeries(in)["exit_r_m"].get<std::vector<double>>(), m.exit_r_m);
  EXPECT_EQ(buildSeries(in)["exit_vz_m_per_s"].size(), m.exit_times_s.size());
  m.exit_r_m.pop_back();
  EXPECT_FALSE(buildResultDocument(in).contains("orifice_profile"));
  const JobSpec frame = parseJobSpec({{"D_over_dp", 5.0}, {"Lz_mm", 3}, {"window", {{"t_max_s", 0.3}}}});
  m.exit_r_m.push_back(0.0);
  EXPECT_FALSE(buildResultDocument(inputsFor(frame, m, T)).contains("orifice_profile"));
}
