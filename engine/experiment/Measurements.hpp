#pragma once
/// @file Measurements.hpp
/// What a job measures while the bed flows (paper sections III-IV): every exit through the
/// outlet plane z = 0, the granular temperature and packing fraction near the outlet, the mean
/// kinetic energy over time (for its decay after each blockage), the bed's packing fraction.
/// All of it is plain data that a checkpoint stores exactly (toJson / fromJson round-trip every
/// double), so a resumed job ends with the same numbers as an unbroken one.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <unordered_set>
#include <vector>

#include "engine/core/Simulation.hpp"

namespace poreflow::engine::experiment {

/// Sums for a time average of T_g and phi in a slab z in [0, height) above the outlet.
struct NearOutletSums {
  std::uint64_t samples = 0;
  double particle_count = 0.0;   ///< sum over samples of the particles in the slab
  double volume_sum_m3 = 0.0;    ///< sum over samples of their volume
  double v_sum[3] = {0, 0, 0};   ///< sum over samples and particles of v
  double v2_sum[3] = {0, 0, 0};  ///< ... of v^2, per component
};

struct Measurements {
  double release_time_s = 0.0;       ///< simulation time of the release; times below are since then
  double bed_top_m = 0.0;            ///< highest sphere centre at the release: re-insertion goes above it
  std::vector<double> exit_times_s;  ///< sorted
  std::vector<ParticleId> exit_ids;
  /// Orifice jobs only (else empty), one per exit: the downward speed at the crossing and the
  /// distance from the hole's axis, for the velocity and density profiles across the hole.
  std::vector<double> exit_vz_m_per_s;
  std::vector<double> exit_r_m;
  std::unordered_set<ParticleId> exited;  ///< each particle exits once
  std::uint64_t reinserted = 0;
  /// Removed spheres not yet re-inserted: the layer above the bed had no room for them (the
  /// spheres of the last batches still lie there); they go in with the next batch.
  std::uint64_t pending_reinsert = 0;
  /// With a plate speed: the exits already matched by a re-insertion on top.
  std::uint64_t exits_reinserted = 0;
  NearOutletSums near_outlet;
  std::vector<double> ke_times_s, ke_mean_J;  ///< mean kinetic energy per particle, sampled
  double bed_phi_sum = 0.0;                   ///< packing fraction of the bed above the frame
  std::uint64_t bed_phi_samples = 0;
  /// With a plate speed: packing fraction of the column the plate carries, from 1.5 dp above the
  /// plate (the layer ordered against it left out) to dp below the outlet. A diagnostic: it reads
  /// low against the bed's (docs/validation.md, "Eq. 1, plate-controlled flow"), as its top takes
  /// in spheres still settling under the outlet and early samples are of a short column. Eq. 1
  /// uses the bed's.
  double plate_column_phi_sum = 0.0;
  std::uint64_t plate_column_phi_samples = 0;

  nlohmann::json toJson() const;
  static Measurements fromJson(const nlohmann::json& j);
};

/// Records the particles that crossed z = 0 downwards since the last call (positions then in
/// `z_before`, by index), with the crossing time interpolated linearly in the interval
/// (t_before, t_now]; a particle counts once. Then z_before becomes the current z. With an
/// orifice plate it also records each exit's speed and distance from the first plate's axis.
void recordExits(const Simulation& sim, std::vector<double>& z_before, double t_before_s, Measurements& m);

/// Adds one sample of the slab z in [0, height_m) to the near-outlet sums.
void sampleNearOutlet(const Simulation& sim, double height_m, NearOutletSums& sums);

/// Packing fraction in the slab z in [z_lo, z_hi) across the box (sphere volumes by centre).
double slabPackingFraction(const Simulation& sim, double z_lo_m, double z_hi_m);

}  // namespace poreflow::engine::experiment
