#pragma once
/// @file WorkerPool.hpp
/// The daemon's in-process executor: `workers` threads, each leasing one job at a time from
/// the queue and running it with the engine (engine/experiment/Experiment.hpp) in its job
/// directory DATA/jobs/<id> (orchestrator/jobdir). Workers x threads per job never exceed the
/// CPUs the daemon may use: the engine's fork-join pool waits for its slowest thread, so an
/// oversubscribed job runs ~3x slower.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "engine/experiment/Experiment.hpp"
#include "orchestrator/queue/JobQueue.hpp"

namespace poreflow::jobdir {
class JobDirectory;
}

namespace poreflow::workers {

struct PoolConfig {
  std::filesystem::path data_dir;
  int workers = 1;
  int threads_per_job = 1;
  double lease_s = 120.0;            ///< a job whose heartbeat stops this long is lost
  double heartbeat_every_s = 2.0;    ///< wall clock between progress writes (heartbeats)
  double checkpoint_every_s = 60.0;  ///< wall clock between checkpoints
  double idle_poll_s = 1.0;          ///< how long an idle worker waits before asking again
  double reap_every_s = 15.0;        ///< how often expired leases are requeued (0: never)
  double busy_backoff_s = 5.0;       ///< first wait of a job whose directory is busy; doubles
  double busy_backoff_max_s = 300.0;
  int worker_nice = 10;  ///< the workers' (and their engine threads') nice value
  /// Keep each settled fill in data_dir/fills and start the jobs of a kept fill hash from it
  /// (jobdir/FillCache.hpp).
  bool reuse_fills = true;
};

/// Checks a configuration against the CPUs this process may use; throws engine::InputError
/// naming the option when workers x threads per job would oversubscribe them.
void checkCores(const PoolConfig& config);

class WorkerPool {
 public:
  WorkerPool(PoolConfig config, queue::JobQueue& queue);
  ~WorkerPool();  ///< stop()
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Wakes an idle worker (a sweep was submitted, a job retried).
  void notify();
  /// Asks every running job to checkpoint and stop (they return to the queue), then joins.
  void stop();
  /// Number of jobs running now.
  int running() const;

 private:
  class Running;
  void loop(int index);
  void reap();
  /// Runs one leased job to its end; a failure is stored as the job's (throws only when the
  /// store itself cannot record it).
  void runLease(const queue::Lease& lease);
  engine::experiment::JobHooks hooksFor(const queue::Lease& lease, jobdir::JobDirectory& dir, Running& run);
  void complete(const queue::Lease& lease, jobdir::JobDirectory& dir, const engine::experiment::JobRun& run);

  PoolConfig m_config;
  queue::JobQueue& m_queue;
  std::vector<std::thread> m_threads;
  std::atomic<bool> m_stopping{false};
  mutable std::mutex m_mutex;
  std::condition_variable m_wake;
  std::uint64_t m_notified = 0;                         ///< counts notify() calls, so that an idle worker wakes for one
  std::map<std::int64_t, std::atomic<bool>*> m_cancel;  ///< running job -> its cancel flag
};

}  // namespace poreflow::workers
