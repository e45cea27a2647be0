#include "engine/experiment/OrificeProfile.hpp"

#include <algorithm>
#include <cmath>

#include "engine/core/Constants.hpp"

namespace poreflow::engine::experiment {

OrificeProfileResult orificeProfile(const std::vector<double>& exit_times_s, const std::vector<double>& exit_vz_m_per_s,
                                    const std::vector<double>& exit_r_m, double t_from_s, double duration_s,
                                    double R_o_m, double V_p_m3, int bins) {
  OrificeProfileResult out;
  const std::size_t nb = static_cast<std::size_t>(bins);
  std::vector<std::size_t> downward(nb, 0);
  std::vector<double> inv_v_sum(nb, 0.0);
  out.bins.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    out.bins[b].r_lo_over_R = static_cast<double>(b) / bins;
    out.bins[b].r_hi_over_R = static_cast<double>(b + 1) / bins;
  }
  for (std::size_t k = 0; k < exit_times_s.size(); ++k) {
    if (exit_times_s[k] < t_from_s) continue;
    // A centre can cross the outlet plane only inside the hole; the last bin takes the rim.
    const std::size_t b = std::min(nb - 1, static_cast<std::size_t>(exit_r_m[k] / R_o_m * bins));
    ++out.bins[b].exits;
    if (exit_vz_m_per_s[k] > 0.0) {
      ++downward[b];
      inv_v_sum[b] += 1.0 / exit_vz_m_per_s[k];
    } else {
      ++out.exits_not_downward;
    }
  }
  for (std::size_t b = 0; b < nb; ++b) {
    OrificeBin& o = out.bins[b];
    const double area_m2 = kPi * R_o_m * R_o_m * (o.r_hi_over_R * o.r_hi_over_R - o.r_lo_over_R * o.r_lo_over_R);
    if (downward[b] > 0) o.v_z_m_per_s = static_cast<double>(downward[b]) / inv_v_sum[b];
    o.phi = duration_s > 0.0 ? V_p_m3 * inv_v_sum[b] / (area_m2 * duration_s) : 0.0;
  }
  return out;
}

}  // namespace poreflow::engine::experiment
