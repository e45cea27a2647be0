#pragma once
/// @file JobQueue.hpp
/// The job queue as a state machine in SQL (schema/migrations/):
///
///   queued --claim--> running --complete--> done
///     ^                 |  \--fail--> failed          (the engine raised; message kept)
///     |                 |---stop (shutdown)--> queued  (resumes from its checkpoint)
///     |                 |---stop (cancel)----> cancelled
///     |                 |---defer (directory busy)--> queued, not claimable before not_before
///     |                 \---requeueLost------> lost    (its worker or the daemon died)
///     \---- retry: failed, lost, cancelled;  claim takes queued and lost jobs alike
///
/// Every change is one IMMEDIATE transaction on the writer connection; a claim is one UPDATE
/// ... RETURNING, so no job is ever leased twice. A claim records its attempt on the job, and
/// every later transition of the run (heartbeat, checkpoint, complete, fail, stop, defer) changes
/// the job only when it comes from that attempt while the job runs: a stale worker, whose lease
/// expired and whose job was requeued (or claimed again), changes nothing and is told so. A
/// result is stored once (results is keyed by job).
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "orchestrator/queue/EventHub.hpp"
#include "orchestrator/store/Database.hpp"

namespace poreflow::queue {

/// The job states of the diagram above, as the jobs table spells them (its CHECK lists the same;
/// tests/unit/test_vocabulary.cpp holds the two, and the OpenAPI document, together).
inline constexpr const char* kJobStates[] = {"queued", "running", "done", "failed", "lost", "cancelled"};
bool isJobState(std::string_view name);

/// Seconds since the Unix epoch; injectable so that tests can expire leases.
using Clock = std::function<double()>;
double systemSeconds();

/// One point of a sweep, its spec already canonical (engine/experiment/JobSpec.hpp).
struct NewJob {
  nlohmann::json spec;
  std::string spec_hash;
  double D_over_dp = 0, mu_s = 0, e = 0, Lx_mm = 0;
  std::int64_t packing_seed = 1;
  double planned_particle_steps = 0;
  /// The spec's study setup and its hash (JobSpec::study_setup): required.
  nlohmann::json study_setup;
  std::string study_setup_hash;
};

struct Submission {
  std::string name;
  nlohmann::json request;  ///< the sweep as submitted, canonical
  int priority = 0;
  std::vector<NewJob> jobs;
};

struct Submitted {
  std::int64_t sweep_id = 0;
  std::vector<std::int64_t> job_ids;  ///< in the order of Submission::jobs
  int created = 0;                    ///< new points
  int attached = 0;                   ///< points already queued, running or requeued for this sweep
  int reused = 0;                     ///< points already done: their results serve this sweep
};

/// A job handed to a worker.
struct Lease {
  std::int64_t job_id = 0;
  std::int64_t attempt_id = 0;
  nlohmann::json spec;
  bool resume = false;  ///< a checkpoint exists and no fresh start was asked for
};

/// The scalar figures of a result document, for the results table.
struct ResultRow {
  std::string state;
  std::optional<double> alpha, alpha_lo, alpha_hi, mean_avalanche, Fr_m, Q_mean_kg_per_s;
  std::int64_t n_clogs = 0, n_exits = 0;
  double t_end_s = 0;
  std::string result_path, result_hash, series_path, series_hash;
  static ResultRow fromDocument(const nlohmann::json& result);
};

/// What a heartbeat tells the worker.
enum class LeaseStatus { Held, CancelRequested, Lost };

class JobQueue {
 public:
  /// `writer` is this queue's own connection (not shared with anything else); `boot_id`
  /// identifies this daemon run.
  JobQueue(store::Database& writer, std::string boot_id, Clock clock = systemSeconds);

  /// Every committed change of a job's state or progress is published here:
  /// {"type": "job", "job_id", "state", ["progress"]} and {"type": "sweep", "sweep_id", "job_ids"}.
  EventHub& events() { return m_events; }
  /// Counts the commits that changed a job's state, a result or a sweep (not progress), so that
  /// answers built from them (the phase diagram) can be kept until it moves.
  std::uint64_t stateVersion() const { return m_state_version.load(); }

  const std::string& bootId() const { return m_boot_id; }

  /// Whether the store takes a write now: this run's row of daemon_runs written in one
  /// transaction, at most every `every_s` (a fresher answer is the last one); nullopt when it
  /// did, else the store's error.
  std::optional<std::string> probeWrite(double every_s = 2.0);

  /// Stores the sweep and its points in one transaction: new points are queued; points
  /// already known attach to this sweep (a cancelled one is queued again). Throws
  /// std::invalid_argument for a job without its study setup.
  Submitted submit(const Submission& s);

  /// Gives each job stored without a study setup (before migration 0005) the one `setup_of`
  /// computes from its spec, in one transaction; a spec it cannot read (nullopt) stays without
  /// one, in no setup's diagram. Returns how many were given one.
  using SetupOf = std::function<std::optional<std::pair<std::string, nlohmann::json>>(const nlohmann::json& spec)>;
  int backfillStudySetups(const SetupOf& setup_of);

  /// The highest-priority queued or lost job, leased to `worker` for `lease_s`, with its
  /// attempt row; nullopt when there is none.
  std::optional<Lease> claim(const std::string& worker, double lease_s);

  /// Extends the lease and stores the progress (JSON); Lost when the job is no longer this
  /// attempt's (requeued after an expiry, or done elsewhere).
  LeaseStatus heartbeat(const Lease& lease, const nlohmann::json& progress, double lease_s);

  // Each transition below returns false (nullopt) and changes nothing when `lease` is not the
  // attempt the job is running under (a stale attempt).

  /// A checkpoint written to `path` (relative to the data directory) at simulated time t, with
  /// the FNV-1a 64 of its bytes.
  bool recordCheckpoint(const Lease& lease, const std::string& path, double sim_time_s, const std::string& hash);

  /// Stores the result and marks the job done, in one transaction.
  bool complete(const Lease& lease, const ResultRow& row);

  bool fail(const Lease& lease, const std::string& error);

  /// The worker stopped the job with a checkpoint (or without one, during the fill): back to
  /// the queue, or to cancelled when a cancel was requested.
  bool stopped(const Lease& lease, std::optional<double> sim_time_s);

  /// The job could not run now (its directory is held by an older run): back to the queue, not
  /// claimable for base_s x 2^(deferrals so far), at most max_s. Returns that wait.
  std::optional<double> defer(const Lease& lease, const std::string& reason, double base_s, double max_s);

  /// Jobs running under another daemon run, or whose lease expired, become lost (attempt
  /// outcome lost) and are claimable again. Returns how many.
  int requeueLost();

  /// Cancel: a queued or lost job at once; a running one when its worker sees the request at
  /// its next heartbeat. False for an unknown job or one already finished.
  bool cancel(std::int64_t job_id);
  /// Cancels every job of the sweep in one transaction; returns how many.
  int cancelSweep(std::int64_t sweep_id);
  /// Deletes the sweep in one transaction: its jobs that no other sweep holds are cancelled (a
  /// running one at its next heartbeat); every job and result stays in the study, so points
  /// other sweeps share, and results already paid for, are kept. nullopt for an unknown sweep;
  /// else how many jobs it cancelled.
  std::optional<int> deleteSweep(std::int64_t sweep_id);
  /// Failed, lost or cancelled jobs go back to the queue; with `fresh`, the next run ignores
  /// the checkpoint. False when the job is in none of those states.
  bool retry(std::int64_t job_id, bool fresh);
  /// Retries the sweep's failed, lost and cancelled jobs, in one transaction; returns how many.
  int retrySweep(std::int64_t sweep_id, bool fresh);

 private:
  bool holds(const Lease& lease);
  int cancelLocked(const std::vector<std::int64_t>& ids, std::vector<std::int64_t>& now_cancelled);
  void retryLocked(const std::vector<std::int64_t>& ids, bool fresh, std::vector<std::int64_t>& retried);
  /// One transaction over the jobs `ids` lists (read inside it).
  int cancelJobs(const std::function<std::vector<std::int64_t>()>& ids);
  int retryJobs(const std::function<std::vector<std::int64_t>()>& ids, bool fresh);
  void endAttempt(const Lease& lease, const char* outcome, std::optional<double> sim_time_s,
                  const std::optional<std::string>& error);

  void publishState(std::int64_t job_id, const char* state);
  std::vector<std::int64_t> sweepJobs(std::int64_t sweep_id);

  store::Database& m_db;
  EventHub m_events;
  std::atomic<std::uint64_t> m_state_version{0};
  std::string m_boot_id;
  std::mutex m_probe_mutex;
  double m_probe_at = -1e300;
  std::optional<std::string> m_probe_error;
  Clock m_clock;
  std::mutex m_mutex;  ///< the connection is used by one thread at a time
};

}  // namespace poreflow::queue
