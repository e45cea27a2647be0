#pragma once
/// @file Experiment.hpp
/// The paper's experiment for one job (sections II-IV; DESIGN.md "the experiment"): build the
/// frame (or the orifice plate), fill the box above the plate at z = 0 with a random packing and
/// let it settle, release the plate (down at U0, or away), record every exit through z = 0,
/// re-insert on top of the bed what falls past the removal plane, stop at the window's end, at
/// the target number of clogs, or at permanent arrest; then the clog statistics and the rest of
/// the result document (schema/result.schema.json).
///
/// This is the call the daemon's workers make: runJob takes the spec, a progress sink, a cancel
/// flag and a checkpoint sink, and can resume from the bytes a checkpoint sink received. A
/// resumed job ends with the same result as an unbroken one (all but its wall-clock figures).
#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/experiment/JobSpec.hpp"

namespace poreflow::engine::experiment {

/// Where a job stands, for a progress line or the API.
struct JobProgress {
  std::string phase;          ///< "frame", "filling", "settling", "flowing", "done"
  double sim_time_s = 0.0;    ///< time since the release (flowing), else since the fill
  double target_s = 0.0;      ///< the window's t_max_s (flowing)
  std::uint64_t exits = 0;
  std::uint64_t clogs = 0;    ///< gaps above t_c so far (auto t_c: the current estimate)
  /// flowing: over the last 5% of the window or 0.05 s, whichever is longer; done: the result's
  /// Q_mean (the window after its warm-up)
  double Q_kg_per_s = 0.0;
  std::size_t particles = 0;
  double particle_steps_per_s = 0.0;
  double eta_s = -1.0;        ///< wall seconds to the window's end; < 0 when unknown
  double ke_ratio = 0.0;      ///< mean KE over m g dp
};

struct JobHooks {
  std::function<void(const JobProgress&)> progress;  ///< called about every progress_every_s
  double progress_every_s = 1.0;                     ///< wall clock
  const std::atomic<bool>* cancel = nullptr;         ///< when it becomes true: checkpoint (not in the fill), return
  /// Receives a complete checkpoint (opaque bytes, checksummed) every spec.checkpoint_every_s of
  /// wall clock, at the release, and on cancel. Store it atomically.
  std::function<void(const std::string&)> checkpoint;
};

struct JobRun {
  bool completed = false;      ///< false: cancelled
  /// When cancelled: whether a checkpoint was handed to the sink. A cancel during the fill has
  /// nothing to keep (a half-filled box is no state to resume): the job starts over.
  bool checkpointed = false;
  nlohmann::json result;       ///< the result document, when completed
  nlohmann::json series;       ///< Q(t), mean KE(t) and the exits (times, ids), when completed
};

/// Runs (or, with `resume`, continues) the job. Throws InputError for a checkpoint of another
/// spec, CheckpointError for a damaged one, BlowUpError if the simulation fails.
JobRun runJob(const JobSpec& spec, const JobHooks& hooks, const std::optional<std::string>& resume = std::nullopt);

/// What a job will be, before it runs (`poreflow run --plan`): for sizing a sweep.
struct JobPlan {
  nlohmann::json frame;         ///< as in the result document
  double D_m = 0.0, dp_m = 0.0, dt_s = 0.0;
  std::size_t particles = 0;
  double box_height_m = 0.0;
  double steps_per_simulated_s = 0.0;
};
/// Builds the frame and sizes the job; runs nothing.
JobPlan planJob(const JobSpec& spec);

/// The version written into results and checkpoints.
const char* poreflowVersion();

}  // namespace poreflow::engine::experiment
