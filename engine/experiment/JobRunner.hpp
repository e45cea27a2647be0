#pragma once
/// @file JobRunner.hpp
/// The job's protocol as one object: the setup, the simulation, the job's state (JobState.hpp)
/// and a method per phase (fill, settle, release, flow step, re-insert, sample, result).
/// runJob (Experiment.hpp) is its one user.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/ThreadPool.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/JobSetup.hpp"
#include "engine/experiment/JobState.hpp"

namespace poreflow::engine::experiment {

class JobRunner {
 public:
  /// Builds the frame and sizes the job (the "frame" phase).
  JobRunner(const JobSpec& spec, const RunOptions& options, const JobHooks& hooks);
  JobRun run(const std::optional<std::string>& resume);

 private:
  using Clock = std::chrono::steady_clock;

  void restore(const std::string& bytes);
  /// Starts from the kept fill of this fill hash, if there is one (false: fill anew).
  bool reuseFill();
  /// Hands the settled state to the fill store, before the release changes anything.
  void keepFill();
  bool fill();                                                        ///< false: stopped (nothing to keep)
  bool fillGrowing();                                                 ///< FillMethod::Growth
  bool fillByRounds();                                                ///< FillMethod::Rounds
  bool settle();                                                      ///< false: stopped with a checkpoint
  bool settleCheck(const SettleSpec& spec, const SettleResult& now);  ///< at each settling check
  void release();
  bool flow();  ///< false: stopped with a checkpoint
  void flowStep();
  void reinsert();
  void sample();
  /// After a sample: whether the run ends here (arrest, target_clogs), with m_state.ended_by set.
  bool endsAtSample();
  JobRun result();

  bool cancelled() const;
  /// Hands a checkpoint to the sink; a failure is a warning, the last good one stays.
  void checkpoint();
  JobRun stopped();
  bool due(Clock::time_point& last, double every_s) const;
  void report(const JobProgress& p);
  void reportFlow();
  void snapshotIfDue();
  double wallSeconds() const;
  double rate() const;
  /// Wall seconds to the job's end at the job's rate so far: `steps_before_flow` steps of
  /// this phase and the next, then the whole window (< 0 before there is a rate).
  double etaBeforeFlow(double steps_before_flow) const;
  /// The settling's planned steps (plannedSettle_s), as the plan counts them.
  double plannedSettleSteps() const;
  double keRatio() const;

  const JobSpec& m_spec;
  RunOptions m_options;
  const JobHooks& m_hooks;
  JobSetup m_setup;
  ThreadPool m_pool;
  std::unique_ptr<Simulation> m_sim;
  JobState m_state;
  bool m_arrested = false;
  bool m_have_checkpoint = false;
  std::vector<double> m_z_before;   ///< positions at the last exit check, by index
  std::uint64_t m_count_every = 1;  ///< samples between clog counts (1% of the window)
  Clock::time_point m_wall_start, m_last_checkpoint, m_last_progress;
  Clock::time_point m_flow_wall_start;
  double m_flow_t_start = 0.0;
  std::uint64_t m_settle_prev_steps = 0;
  double m_settle_prev_ke = 0.0;
  std::uint64_t m_vtk_written = 0;  ///< index of the next particle snapshot
  std::optional<JobPhase> m_reported_phase;
};

}  // namespace poreflow::engine::experiment
