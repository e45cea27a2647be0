#pragma once
/// @file JobState.hpp
/// Everything a job carries besides the engine's state: its phase, its counters and its
/// measurements, with one toJson / fromJson. A job checkpoint is the engine's checkpoint
/// container (engine/core/Checkpoint.hpp) holding the spec, this state and the simulation.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "engine/core/Simulation.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/Measurements.hpp"

namespace poreflow::engine::experiment {

struct JobState {
  JobPhase phase = JobPhase::Frame;
  std::uint64_t phase_steps = 0;  ///< steps taken in the current phase
  double wall_s = 0.0;            ///< wall time of the sessions before this one
  double particle_steps = 0.0;
  std::uint64_t settle_steps = 0;
  std::uint64_t fill_steps = 0;  ///< of the fill (growth or rounds), before the settling
  int fill_increment = 0;        ///< Filling, growth: increments done (a checkpoint resumes after it)
  /// At the release: the wall seconds so far, the packing fraction of the bed above the frame
  /// and of the frame's pores (0 before the release).
  double release_wall_s = 0.0, release_bed_phi = 0.0, release_pore_phi = 0.0;
  double fill_top_m = 0.0;           ///< top of the spheres inserted above the frame
  std::uint64_t clogs_reported = 0;  ///< progress never reports fewer
  std::string ended_by;              ///< Done: "t_max", "target_clogs" or "arrest"
  nlohmann::json extended_from;      ///< null, or {"spec_hash", "t_end_s"} of the run extended
  /// null, or {"fill_hash", "spec_hash", "release_wall_s"}: the kept fill this job started from,
  /// the job that settled it and that job's wall seconds to its release (FillStore).
  nlohmann::json fill_reused;
  /// True only in the state handed to a FillStore: settled, at the release's eve. A checkpoint
  /// taken while settling is in the same phase but not settled, and is never taken for a fill.
  bool settled_fill = false;
  Measurements m;

  nlohmann::json toJson() const;
  static JobState fromJson(const nlohmann::json& j);
};

/// The job checkpoint's contents.
struct JobCheckpoint {
  std::string version;        ///< poreflow's, at the write
  std::string engine_source;  ///< engineSourceHash() of the build that wrote it ("" before it was recorded)
  nlohmann::json spec;        ///< the canonical spec
  std::string spec_hash, setup_hash;
  JobState state;
  std::string engine;  ///< engine/core/Checkpoint.hpp's bytes of the simulation
};

/// Whether `spec` may continue from `c`: the same job, or the same setup with a window no
/// shorter than the run has flowed (not plate-controlled: its box follows the window). Throws
/// InputError naming the fields that differ otherwise; returns true when it extends the run.
bool continuesFrom(const JobSpec& spec, const JobCheckpoint& c);

std::string packJobCheckpoint(const JobSpec& spec, const JobState& state, const Simulation& sim);
/// Throws CheckpointError naming the problem (`source` first).
JobCheckpoint unpackJobCheckpoint(std::string_view bytes, const std::string& source = "job checkpoint");

}  // namespace poreflow::engine::experiment
