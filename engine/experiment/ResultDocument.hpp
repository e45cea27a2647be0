#pragma once
/// @file ResultDocument.hpp
/// A job's result document (schema/result.schema.json) and its series, from what the run
/// measured. Pure functions of their inputs: a resumed run gives the same document.
#include <nlohmann/json.hpp>
#include <string>

#include "engine/experiment/JobSpec.hpp"
#include "engine/experiment/Measurements.hpp"

namespace poreflow::engine::experiment {

struct ResultInputs {
  const JobSpec* spec = nullptr;
  const Measurements* measurements = nullptr;
  nlohmann::json frame_info;  ///< cells, struts, V_F, D of the frame built (and the orifice)
  double D_m = 0.0, dp_m = 0.0, particle_mass_kg = 0.0;
  std::size_t particles = 0;
  double dt_s = 0.0;
  std::uint64_t settle_steps = 0;
  /// The fill before the release: steps of growth and of settling, the packing fractions of
  /// the settled bed and of the frame's pores (its wall seconds: release_wall_s).
  nlohmann::json fill;
  double window_s = 0.0;  ///< simulated time from the release to the end
  std::string ended_by;   ///< "t_max", "target_clogs" or "arrest"
  bool arrested = false;
  double near_outlet_height_m = 0.0;
  double wall_s = 0.0, particle_steps = 0.0;
  double release_wall_s = 0.0;  ///< wall seconds from the start to the release (the fill's)
  int threads = 1;
  std::string version;
  /// {"spec_hash", "t_end_s"} of the run this one extended, or null.
  nlohmann::json extended_from;
  /// {"fill_hash", "spec_hash", "release_wall_s"} of the kept fill this job started from, or null.
  nlohmann::json fill_reused;
};

/// Lags after a blockage at which the mean KE is compared with its value at the blockage [s].
inline constexpr double kKeLags_s[] = {0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0};

nlohmann::json buildResultDocument(const ResultInputs& in);
nlohmann::json buildSeries(const ResultInputs& in);

/// The width of the Q(t) bins for a window [s]: 0.01 s, or 1/50 of a window shorter than 0.5 s.
double flowBinWidth(double window_s);

}  // namespace poreflow::engine::experiment
