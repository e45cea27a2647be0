#pragma once
/// @file Experiment.hpp
/// The paper's experiment for one job (sections II-IV; docs/experiment.md, "The experiment"):
/// build the frame (or the orifice plate), fill the box above the plate at z = 0 with a random
/// packing and let it settle, release the plate (down at U0, or away), record every exit through
/// z = 0, re-insert on top of the bed what falls past the removal plane, stop at the window's
/// end, at the target number of clogs, or at permanent arrest; then the clog statistics and the
/// rest of the result document (schema/result.schema.json).
///
/// This is the call the daemon's workers make: runJob takes the spec, the run options, a
/// progress sink, a cancel flag and a checkpoint sink, and can resume from the bytes a
/// checkpoint sink received. A resumed job ends with the same result as an unbroken one (all
/// but its wall-clock figures). The work itself is engine/experiment/JobRunner.hpp's.
#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/experiment/JobSpec.hpp"
namespace poreflow::engine {
class Simulation;
}

namespace poreflow::engine::experiment {

/// How a job runs, apart from what it computes (none of it changes the result).
struct RunOptions {
  /// Engine threads; results are bitwise the same for any count. runJob clamps it to the CPUs
  /// this process may use (sched_getaffinity): more would only wait on each other.
  int threads = 1;
  double checkpoint_every_s = 300.0;  ///< wall clock between periodic checkpoints [s]
  double progress_every_s = 1.0;      ///< wall clock between progress reports [s]
  /// Simulated time between particle snapshots (VTK, ParaView) [s]; 0: none. The frame's
  /// surface goes to `vtk_dir`/frame.vtk once, particles to particles_NNNNNN.vtk.
  double vtk_every_s = 0.0;
  std::string vtk_dir;
};

enum class JobPhase { Frame, Filling, Settling, Flowing, Done };
const char* phaseName(JobPhase phase);

/// Where a job stands, for a progress line, the daemon and the API. Counts never decrease.
struct JobProgress {
  JobPhase phase = JobPhase::Frame;
  /// The simulation's clock [s], from the start of the fill: what a checkpoint records.
  double sim_time_s = 0.0;
  double flow_time_s = 0.0;  ///< flowing, done: simulated time since the release [s]
  double target_s = 0.0;     ///< the window's t_max_s (flowing, done), for flow_time_s
  FillMethod fill_method = FillMethod::Rounds;
  int fill_increment = 0;           ///< filling, growth: increments done (GrowthFillSpec)
  int fill_increments = 0;          ///< filling, growth: increments in all
  double fill_radius_fraction = 0;  ///< filling, growth: the spheres' radius over the full one
  int fill_round = 0;               ///< filling, rounds: rounds of insertion into the frame so far
  std::size_t fill_placed = 0;      ///< filling, rounds: spheres placed in the frame so far
  std::size_t fill_target = 0;      ///< filling, rounds: spheres the frame takes at most
  double ke_ratio = 0.0;            ///< mean KE over m g dp
  double ke_target = 0.0;           ///< settling: the ratio at which the bed counts as at rest
  std::uint64_t exits = 0;
  /// Flowing: gaps above t_c so far (automatic t_c: the current estimate), never fewer than
  /// reported before; done: the result's n_clogs, from the t_c of the whole window.
  std::uint64_t clogs = 0;
  double Q_kg_per_s = 0.0;  ///< flowing: over the last Q_interval_s; done: the window's Q_mean
  double Q_interval_s = 0.0;
  std::size_t particles = 0;
  double particle_steps_per_s = 0.0;
  /// Done so far: the fill, the settling and the flow (not a kept fill's, which was another job's).
  double particle_steps = 0.0;
  /// Wall seconds to the job's end at its rate so far: before the release the rest of the
  /// fill, the settling's planned or extrapolated steps and the window; < 0 unknown (the rounds'
  /// fill, whose rounds are not counted ahead).
  double eta_s = -1.0;

  nlohmann::json toJson() const;
};

/// Settled fills kept by JobSpec::fill_hash (the state at the settling's end, as a job checkpoint
/// of the job that settled it), so that a job with the same fill starts from it at the release.
/// `find` returns the bytes kept for a hash, or nothing; a throw, or bytes that do not unpack to
/// a settled fill of that hash by this poreflow version, are reported through JobHooks::warning
/// and the job fills anew. `keep` stores them (atomically, replacing what was kept); a throw is
/// a warning.
struct FillStore {
  std::function<std::optional<std::string>(const std::string& fill_hash)> find;
  std::function<void(const std::string& fill_hash, const std::string& bytes)> keep;
};

struct JobHooks {
  std::function<void(const JobProgress&)> progress;  ///< about every RunOptions::progress_every_s
  const std::atomic<bool>* cancel = nullptr;         ///< when it becomes true: checkpoint, return
  /// Receives a complete checkpoint (opaque bytes, checksummed) periodically, at the release, on
  /// cancel and at the end. Store it atomically; a throw is reported through `warning` and the
  /// run goes on (the last good checkpoint stays the one to resume from).
  std::function<void(const std::string&)> checkpoint;
  std::function<void(const std::string&)> warning;  ///< a problem the run survived
  /// Called once at the release, with the settled bed and the frame as they flow from (`poreflow
  /// run --write-liggghts-at-release`); not called when a run resumes after it.
  std::function<void(const Simulation&)> released;
  FillStore fills;  ///< unset: every job fills and settles its own bed
};

struct JobRun {
  bool completed = false;  ///< false: cancelled
  /// When cancelled: whether a checkpoint was handed to the sink. A cancel during the rounds'
  /// fill has nothing to keep (a half-poured box is no state to resume): the job starts over; the
  /// growth fill checkpoints after its increments and goes on from the last.
  bool checkpointed = false;
  nlohmann::json result;  ///< the result document, when completed
  nlohmann::json series;  ///< Q(t), mean KE(t) and the exits (times, ids), when completed
  /// This session's flow, when completed: wall seconds in the flow loop and the simulated
  /// seconds it covered (0 when this session did not flow). What `poreflow bench --case point`
  /// times: the frame's build, a restore and the result document left out.
  double flow_wall_s = 0.0, flow_simulated_s = 0.0;
};

/// Runs (or, with `resume`, continues) the job. A checkpoint of the same setup with a shorter
/// window extends that run. Throws InputError for a checkpoint of another job (naming the
/// fields that differ), CheckpointError for a damaged one, InitialStateError for a placement
/// the engine refuses, SettleError if the bed does not come to rest, BlowUpError if the
/// simulation fails.
JobRun runJob(const JobSpec& spec, const RunOptions& options, const JobHooks& hooks,
              const std::optional<std::string>& resume = std::nullopt);

/// What a job will be, before it runs (`poreflow run --plan`, a sweep's dry run): from the
/// seed lattice alone, without building the frame, so it answers at once for any spec.
struct JobPlan {
  std::size_t cells = 0;  ///< N_D, the frame's pores (exact)
  double D_m = 0.0;       ///< estimated (see JobSetup.hpp); the built frame's D is within 1%
  double dp_m = 0.0, dt_s = 0.0;
  std::size_t particles = 0;
  double steps_per_simulated_s = 0.0;
  /// Steps of the flow window and the particle-steps of fill, settling and window together.
  double window_steps = 0.0, particle_steps = 0.0;

  nlohmann::json toJson() const;
};
/// Throws InputError when the job is beyond what one job can run.
JobPlan planJob(const JobSpec& spec);

/// The version written into results and checkpoints (the project's, from CMake).
const char* poreflowVersion();
/// The SHA-256 of the engine's sources at the build (engine/experiment/EngineSourceHash.cmake):
/// a kept fill is used only by the build that settled it, whatever the version says.
const char* engineSourceHash();

}  // namespace poreflow::engine::experiment
