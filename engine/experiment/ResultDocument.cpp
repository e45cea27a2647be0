#include "engine/experiment/ResultDocument.hpp"

#include <algorithm>
#include <cmath>

#include "engine/core/Constants.hpp"
#include "engine/experiment/OrificeProfile.hpp"
#include "engine/stats/ClogStatistics.hpp"

namespace poreflow::engine::experiment {

using json = nlohmann::json;

namespace {

/// Mean KE per particle at time t [s since release], linear between samples; nullopt outside.
std::optional<double> keAt(const Measurements& m, double t) {
  const auto& ts = m.ke_times_s;
  if (ts.empty() || t < ts.front() || t > ts.back()) return std::nullopt;
  const auto it = std::lower_bound(ts.begin(), ts.end(), t);
  const std::size_t k = static_cast<std::size_t>(it - ts.begin());
  if (k == 0 || ts[k] == t) return m.ke_mean_J[k];
  const double f = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
  return m.ke_mean_J[k - 1] + f * (m.ke_mean_J[k] - m.ke_mean_J[k - 1]);
}

/// Exits per bin of width w over [0, window), as kg/s.
std::vector<double> binnedFlow(const std::vector<double>& t, double window, double w, double mass) {
  const std::size_t n = static_cast<std::size_t>(std::ceil(window / w - 1e-9));
  std::vector<double> q(std::max<std::size_t>(n, 1), 0.0);
  for (double x : t) q[std::min(q.size() - 1, static_cast<std::size_t>(x / w))] += mass / w;
  return q;
}

/// Orifice jobs: the profiles across the hole over the window after the warm-up, in four annuli
/// (the innermost, r < R_o / 4, gives the centre's v0 and phi0); null without the per-exit lists.
json orificeProfileJson(const ResultInputs& in, double warmup_s) {
  const Measurements& m = *in.measurements;
  const std::size_t n = m.exit_times_s.size();
  if (in.spec->geometry != Geometry::Orifice || m.exit_vz_m_per_s.size() != n || m.exit_r_m.size() != n) return nullptr;
  const double R_o = 0.5 * in.spec->Do_over_dp * in.dp_m;
  const double V_p = sphereVolume(0.5 * in.dp_m);
  const OrificeProfileResult p = orificeProfile(m.exit_times_s, m.exit_vz_m_per_s, m.exit_r_m, warmup_s,
                                                std::max(0.0, in.window_s - warmup_s), R_o, V_p, 4);
  json bins = json::array();
  for (const OrificeBin& b : p.bins)
    bins.push_back({{"r_over_R_o", {b.r_lo_over_R, b.r_hi_over_R}},
                    {"exits", b.exits},
                    {"v_z_m_per_s", b.v_z_m_per_s ? json(*b.v_z_m_per_s) : json(nullptr)},
                    {"phi", b.phi}});
  const std::optional<double> v0 = p.bins.front().v_z_m_per_s;
  return {{"R_o_mm", 1e3 * R_o},
          {"exits_not_downward", p.exits_not_downward},
          {"bins", bins},
          {"v0_m_per_s", v0 ? json(*v0) : json(nullptr)},
          {"v0_over_sqrt_g_Do", v0 ? json(*v0 / std::sqrt(kG_m_per_s2 * 2.0 * R_o)) : json(nullptr)},
          {"phi0", p.bins.front().phi}};
}

/// The clog statistics of the window [0, max(T, last exit)].
ClogStats analyseWindow(const ResultInputs& in) {
  const Measurements& m = *in.measurements;
  ClogStatsOptions opt;
  opt.t_c_s = in.spec->t_c_s;
  opt.t_start_s = 0.0;
  opt.t_end_s = std::max(in.window_s, m.exit_times_s.empty() ? 0.0 : m.exit_times_s.back());
  opt.arrested = in.arrested;
  return analyseExits(m.exit_times_s, opt);
}

/// The release's transient, left out of the flow rate. With a plate speed the warm-up lasts until
/// the plate has carried the layer ordered against it (denser than the bed: docs/validation.md,
/// "Eq. 1, plate-controlled flow") past the outlet, 1.5 dp of travel.
double flowWarmup_s(const JobSpec& s, double dp_m, double window_s) {
  double warmup = std::min(0.1, 0.2 * window_s);
  if (s.U0_m_per_s) warmup = std::min(std::max(warmup, 1.5 * dp_m / *s.U0_m_per_s), 0.5 * window_s);
  return warmup;
}

/// The mean flow rate over the window after the warm-up, with the paper's Eq. 1 for it (plate
/// speed U0) or Q_m and Fr_m (gravity-limited).
json flowRateJson(const ResultInputs& in, double warmup_s) {
  const JobSpec& s = *in.spec;
  const Measurements& m = *in.measurements;
  const double T = in.window_s;
  const auto after = std::lower_bound(m.exit_times_s.begin(), m.exit_times_s.end(), warmup_s);
  const double n_after = static_cast<double>(m.exit_times_s.end() - after);
  const double Q_mean = T > warmup_s ? n_after * in.particle_mass_kg / (T - warmup_s) : 0.0;
  const double S_P = s.Lx_m * s.Ly_m;
  // No sample: the bed is thinner than the 4 dp its slab leaves out; nothing was measured.
  const bool bed_measured = m.bed_phi_samples > 0;
  const double bed_phi = bed_measured ? m.bed_phi_sum / static_cast<double>(m.bed_phi_samples) : 0.0;
  json flow = {{"Q_mean_kg_per_s", Q_mean},
               {"warmup_s", warmup_s},
               {"S_P_mm2", 1e6 * S_P},
               {"bed_phi", bed_measured ? json(bed_phi) : json(nullptr)},
               {"plate_column_phi", nullptr}};
  if (m.plate_column_phi_samples > 0)
    flow["plate_column_phi"] = m.plate_column_phi_sum / static_cast<double>(m.plate_column_phi_samples);
  if (s.U0_m_per_s) {
    // The paper's Eq. 1, Q = rho_p phi Lx Ly U0, with the bed's measured phi.
    flow["U0_m_per_s"] = *s.U0_m_per_s;
    flow["Q_eq1_kg_per_s"] = bed_measured ? json(s.rho_p_kg_m3 * bed_phi * S_P * *s.U0_m_per_s) : json(nullptr);
    flow["Q_m_kg_per_s"] = nullptr;
    flow["Fr_m"] = nullptr;
  } else {
    // Gravity-limited: the mean rate is the maximum rate Q_m; Fr_m = Q_m / (S_P rho_p sqrt(g dp)).
    flow["U0_m_per_s"] = "open";
    flow["Q_eq1_kg_per_s"] = nullptr;
    flow["Q_m_kg_per_s"] = Q_mean;
    flow["Fr_m"] = Q_mean / (S_P * s.rho_p_kg_m3 * std::sqrt(kG_m_per_s2 * in.dp_m));
  }
  return flow;
}

/// Near the outlet: T_g = (m/3) sum_c (<v_c^2> - <v_c>^2), <> over time and the slab; phi the
/// mean sphere volume in the slab over the slab's volume (frame included in the volume).
json nearOutletJson(const ResultInputs& in) {
  const NearOutletSums& no = in.measurements->near_outlet;
  const double S_P = in.spec->Lx_m * in.spec->Ly_m;
  json near = {{"height_mm", 1e3 * in.near_outlet_height_m}, {"samples", no.samples}};
  if (no.particle_count > 0) {
    double var = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double mean = no.v_sum[c] / no.particle_count;
      var += std::max(0.0, no.v2_sum[c] / no.particle_count - mean * mean);
    }
    near["T_g_J"] = in.particle_mass_kg / 3.0 * var;
    near["mean_particles"] = no.particle_count / static_cast<double>(no.samples);
  } else {
    near["T_g_J"] = nullptr;
    near["mean_particles"] = 0.0;
  }
  near["phi"] = no.samples ? json(no.volume_sum_m3 / static_cast<double>(no.samples) / (S_P * in.near_outlet_height_m))
                           : json(nullptr);
  return near;
}

/// The clogs as (start, duration tau): each starts at the exit before a gap above t_c; the
/// censored one, if any, at the last exit.
std::vector<std::pair<double, double>> clogStartsAndDurations(const std::vector<double>& t, const ClogStats& cs) {
  std::vector<std::pair<double, double>> clogs;
  for (std::size_t k = 1; k < t.size(); ++k)
    if (t[k] - t[k - 1] > *cs.t_c_s) clogs.push_back({t[k - 1], t[k] - t[k - 1]});
  if (cs.censored_clog_s && !t.empty()) clogs.push_back({t.back(), *cs.censored_clog_s});
  return clogs;
}

/// Mean KE after each blockage relative to its value at the blockage (Fig. 3c); a lag counts for
/// the clogs still blocked then. Empty without a threshold t_c.
json keAfterClogJson(const Measurements& m, const ClogStats& cs) {
  json decay = json::array();
  if (!cs.t_c_s) return decay;
  const auto clogs = clogStartsAndDurations(m.exit_times_s, cs);
  for (double lag : kKeLags_s) {
    double sum = 0.0;
    int n = 0;
    for (const auto& [start, duration] : clogs) {
      if (lag > duration) continue;
      const auto e0 = keAt(m, start), e = keAt(m, start + lag);
      if (!e0 || !e || *e0 <= 0.0) continue;
      sum += *e / *e0;
      ++n;
    }
    if (n > 0) decay.push_back({{"lag_s", lag}, {"mean_ke_ratio", sum / n}, {"clogs", n}});
  }
  return decay;
}

json provenanceJson(const ResultInputs& in) {
  json provenance = {{"poreflow_version", in.version},
                     {"threads", in.threads},
                     {"wall_s", in.wall_s},
                     {"particle_steps", in.particle_steps},
                     {"particle_steps_per_s", in.wall_s > 0 ? in.particle_steps / in.wall_s : 0.0},
                     {"seeds", {{"frame", in.spec->frame_seed}, {"packing", in.spec->packing_seed}}}};
  if (!in.extended_from.is_null()) provenance["extended_from"] = in.extended_from;
  if (in.release_wall_s > 0) provenance["release_wall_s"] = in.release_wall_s;
  if (!in.fill_reused.is_null()) provenance["fill_reused"] = in.fill_reused;
  return provenance;
}

}  // namespace

double flowBinWidth(double window_s) { return window_s < 0.5 ? window_s / 50.0 : 0.01; }

json buildResultDocument(const ResultInputs& in) {
  const JobSpec& s = *in.spec;
  const Measurements& m = *in.measurements;
  const double T = in.window_s;
  const ClogStats cs = analyseWindow(in);
  const double warmup = flowWarmup_s(s, in.dp_m, T);

  const double bin = flowBinWidth(T);
  json doc;
  doc["schema"] = "poreflow/result.schema.json";
  doc["spec_hash"] = s.hash;
  doc["spec"] = s.canonical;
  doc["frame"] = in.frame_info;
  doc["D_mm"] = 1e3 * in.D_m;
  doc["dp_mm"] = 1e3 * in.dp_m;
  doc["particles"] = in.particles;
  doc["dt_s"] = in.dt_s;
  doc["settle_steps"] = in.settle_steps;
  if (!in.fill.is_null()) doc["fill"] = in.fill;
  doc["window"] = {{"t_start_s", 0.0}, {"t_end_s", T}, {"ended_by", in.ended_by}};
  doc["exits"] = {{"count", m.exit_times_s.size()},
                  {"reinserted", m.reinserted},
                  {"reinsert_pending", m.pending_reinsert},
                  {"Q_bin_s", bin},
                  {"Q_kg_per_s", binnedFlow(m.exit_times_s, T, bin, in.particle_mass_kg)}};
  doc["clogs"] = json::parse(toJson(cs).dump());
  doc["state"] = toString(cs.state);
  doc["flow_rate"] = flowRateJson(in, warmup);
  doc["near_outlet"] = nearOutletJson(in);
  if (json profile = orificeProfileJson(in, warmup); !profile.is_null()) doc["orifice_profile"] = profile;
  doc["ke_after_clog"] = keAfterClogJson(m, cs);
  doc["provenance"] = provenanceJson(in);
  return doc;
}

json buildSeries(const ResultInputs& in) {
  const Measurements& m = *in.measurements;
  const double bin = flowBinWidth(in.window_s);
  json series = {{"spec_hash", in.spec->hash},
                 {"t_start_s", 0.0},
                 {"t_end_s", in.window_s},
                 {"arrested", in.arrested},
                 {"exit_times_s", m.exit_times_s},
                 {"exit_ids", m.exit_ids},
                 {"Q_bin_s", bin},
                 {"Q_kg_per_s", binnedFlow(m.exit_times_s, in.window_s, bin, in.particle_mass_kg)},
                 {"ke_times_s", m.ke_times_s},
                 {"ke_mean_J", m.ke_mean_J}};
  if (in.spec->t_c_s) series["t_c"] = *in.spec->t_c_s;
  if (!m.exit_r_m.empty()) {  // orifice jobs: what orifice_profile is built from, per exit
    series["exit_vz_m_per_s"] = m.exit_vz_m_per_s;
    series["exit_r_m"] = m.exit_r_m;
  }
  return series;
}

}  // namespace poreflow::engine::experiment
