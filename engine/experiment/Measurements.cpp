#include "engine/experiment/Measurements.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "engine/core/Constants.hpp"
#include "engine/core/frame/Frame.hpp"

namespace poreflow::engine::experiment {

using json = nlohmann::json;

json Measurements::toJson() const {
  std::vector<ParticleId> ids(exited.begin(), exited.end());
  std::sort(ids.begin(), ids.end());
  const NearOutletSums& n = near_outlet;
  return {{"release_time_s", release_time_s},
          {"bed_top_m", bed_top_m},
          {"exit_times_s", exit_times_s},
          {"exit_ids", exit_ids},
          {"exit_vz_m_per_s", exit_vz_m_per_s},
          {"exit_r_m", exit_r_m},
          {"exited", ids},
          {"reinserted", reinserted},
          {"pending_reinsert", pending_reinsert},
          {"exits_reinserted", exits_reinserted},
          {"near_outlet",
           {{"samples", n.samples},
            {"particle_count", n.particle_count},
            {"volume_sum_m3", n.volume_sum_m3},
            {"v_sum", {n.v_sum[0], n.v_sum[1], n.v_sum[2]}},
            {"v2_sum", {n.v2_sum[0], n.v2_sum[1], n.v2_sum[2]}}}},
          {"ke_times_s", ke_times_s},
          {"ke_mean_J", ke_mean_J},
          {"bed_phi_sum", bed_phi_sum},
          {"bed_phi_samples", bed_phi_samples},
          {"plate_column_phi_sum", plate_column_phi_sum},
          {"plate_column_phi_samples", plate_column_phi_samples}};
}

Measurements Measurements::fromJson(const json& j) {
  Measurements m;
  m.release_time_s = j.at("release_time_s");
  m.bed_top_m = j.at("bed_top_m");
  m.exit_times_s = j.at("exit_times_s").get<std::vector<double>>();
  m.exit_ids = j.at("exit_ids").get<std::vector<ParticleId>>();
  // Absent from older checkpoints: an orifice job resumed from one has no profile.
  m.exit_vz_m_per_s = j.value("exit_vz_m_per_s", std::vector<double>{});
  m.exit_r_m = j.value("exit_r_m", std::vector<double>{});
  for (ParticleId id : j.at("exited").get<std::vector<ParticleId>>()) m.exited.insert(id);
  m.reinserted = j.at("reinserted");
  m.pending_reinsert = j.at("pending_reinsert");
  m.exits_reinserted = j.at("exits_reinserted");
  const json& n = j.at("near_outlet");
  m.near_outlet.samples = n.at("samples");
  m.near_outlet.particle_count = n.at("particle_count");
  m.near_outlet.volume_sum_m3 = n.at("volume_sum_m3");
  for (int c = 0; c < 3; ++c) {
    m.near_outlet.v_sum[c] = n.at("v_sum").at(c);
    m.near_outlet.v2_sum[c] = n.at("v2_sum").at(c);
  }
  m.ke_times_s = j.at("ke_times_s").get<std::vector<double>>();
  m.ke_mean_J = j.at("ke_mean_J").get<std::vector<double>>();
  m.bed_phi_sum = j.at("bed_phi_sum");
  m.bed_phi_samples = j.at("bed_phi_samples");
  // Absent from checkpoints of 0.4.0.
  m.plate_column_phi_sum = j.value("plate_column_phi_sum", 0.0);
  m.plate_column_phi_samples = j.value("plate_column_phi_samples", std::uint64_t{0});
  return m;
}

namespace {

/// Puts the entries of v from `first` on in the given order (indices into v); a list without
/// them (the orifice lists of a frame job, empty) is left alone.
template <class T>
void reorderTail(std::vector<T>& v, std::size_t first, const std::vector<std::size_t>& order) {
  if (v.size() < first + order.size()) return;
  std::vector<T> tail;
  tail.reserve(order.size());
  for (std::size_t k : order) tail.push_back(v[k]);
  std::copy(tail.begin(), tail.end(), v.begin() + static_cast<std::ptrdiff_t>(first));
}

}  // namespace

void recordExits(const Simulation& sim, std::vector<double>& z_before, double t_before_s, Measurements& m) {
  const ParticleStore& p = sim.particles();
  const double t_now = sim.time();
  const std::size_t first_new = m.exit_times_s.size();
  const frame::Frame* f = sim.frame();
  const frame::OrificePlate* plate = f && !f->plates.empty() ? &f->plates.front() : nullptr;
  // A job resumed from a checkpoint without the lists keeps them empty (they would not align).
  if (m.exit_vz_m_per_s.size() != first_new || m.exit_r_m.size() != first_new) plate = nullptr;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double z0 = i < z_before.size() ? z_before[i] : p.z[i];
    const double z1 = p.z[i];
    if (z0 >= 0.0 && z1 < 0.0 && m.exited.insert(p.id[i]).second) {
      const double f_step = z0 / (z0 - z1);  // in (0, 1]
      m.exit_times_s.push_back(t_before_s + f_step * (t_now - t_before_s) - m.release_time_s);
      m.exit_ids.push_back(p.id[i]);
      if (!plate) continue;
      // The speed at the step's end: over the kObserveEvery steps since the crossing gravity
      // adds ~1e-4 m/s to speeds of ~0.1 m/s.
      m.exit_vz_m_per_s.push_back(-p.vz[i]);
      m.exit_r_m.push_back(std::hypot(p.x[i] - plate->centre_m.x(), p.y[i] - plate->centre_m.y()));
    }
  }
  // Keep the lists sorted by time (several exits in one interval come in index order).
  if (m.exit_times_s.size() - first_new > 1) {
    std::vector<std::size_t> order(m.exit_times_s.size() - first_new);
    std::iota(order.begin(), order.end(), first_new);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return m.exit_times_s[a] < m.exit_times_s[b]; });
    reorderTail(m.exit_times_s, first_new, order);
    reorderTail(m.exit_ids, first_new, order);
    reorderTail(m.exit_vz_m_per_s, first_new, order);
    reorderTail(m.exit_r_m, first_new, order);
  }
  z_before.assign(p.z.begin(), p.z.end());
}

void sampleNearOutlet(const Simulation& sim, double height_m, NearOutletSums& s) {
  const ParticleStore& p = sim.particles();
  ++s.samples;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(p.z[i] >= 0.0 && p.z[i] < height_m)) continue;
    s.particle_count += 1.0;
    s.volume_sum_m3 += sphereVolume(p.radius[i]);
    const double v[3] = {p.vx[i], p.vy[i], p.vz[i]};
    for (int c = 0; c < 3; ++c) {
      s.v_sum[c] += v[c];
      s.v2_sum[c] += v[c] * v[c];
    }
  }
}

double slabPackingFraction(const Simulation& sim, double z_lo_m, double z_hi_m) {
  const ParticleStore& p = sim.particles();
  const Box& b = sim.config().box;
  double v = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.z[i] >= z_lo_m && p.z[i] < z_hi_m) v += sphereVolume(p.radius[i]);
  const double slab = (b.hi_m.x() - b.lo_m.x()) * (b.hi_m.y() - b.lo_m.y()) * (z_hi_m - z_lo_m);
  return slab > 0.0 ? v / slab : 0.0;
}

}  // namespace poreflow::engine::experiment
