#include "orchestrator/workers/WorkerPool.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/experiment/Experiment.hpp"
#include "orchestrator/jobdir/FillCache.hpp"
#include "orchestrator/jobdir/JobDirectory.hpp"

namespace poreflow::workers {

namespace fs = std::filesystem;
using namespace poreflow::engine::experiment;
using Clock = std::chrono::steady_clock;

namespace {
std::string fileHash(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return fnv1a64Hex(s.str());
}
}  // namespace

void checkCores(const PoolConfig& c) {
  if (c.workers < 1) throw engine::InputError("--workers must be >= 1");
  if (c.threads_per_job < 1) throw engine::InputError("--threads-per-job must be >= 1");
  const int cpus = engine::usableCpus();
  if (c.workers * c.threads_per_job > cpus)
    throw engine::InputError("--workers " + std::to_string(c.workers) + " x --threads-per-job " +
                             std::to_string(c.threads_per_job) + " is more than the " + std::to_string(cpus) +
                             " CPUs this process may use: a fork-join job beside another runs ~3x slower");
}

WorkerPool::WorkerPool(PoolConfig config, queue::JobQueue& queue) : m_config(std::move(config)), m_queue(queue) {
  for (int k = 0; k < m_config.workers; ++k) m_threads.emplace_back([this, k] { loop(k); });
  if (m_config.reap_every_s > 0) m_threads.emplace_back([this] { reap(); });
}

WorkerPool::~WorkerPool() { stop(); }

void WorkerPool::notify() {
  {
    std::lock_guard lock(m_mutex);
    ++m_notified;
  }
  m_wake.notify_all();
}

int WorkerPool::running() const {
  std::lock_guard lock(m_mutex);
  return static_cast<int>(m_cancel.size());
}

void WorkerPool::stop() {
  {
    std::lock_guard lock(m_mutex);
    m_stopping = true;
    for (auto& [id, flag] : m_cancel) *flag = true;
  }
  m_wake.notify_all();
  for (auto& t : m_threads)
    if (t.joinable()) t.join();
  m_threads.clear();
}

void WorkerPool::reap() {
  while (!m_stopping) {
    {
      std::unique_lock lock(m_mutex);
      m_wake.wait_for(lock, std::chrono::duration<double>(m_config.reap_every_s), [this] { return m_stopping.load(); });
    }
    if (m_stopping) return;
    try {
      if (m_queue.requeueLost() > 0) notify();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "poreflowd: cannot requeue expired leases: %s\n", e.what());
    }
  }
}

void WorkerPool::loop(int index) {
  // Workers are the batch load: below the HTTP threads, so that the API answers while every
  // core simulates. Linux keeps a nice value per thread; the engine's threads, started from
  // this one, inherit it.
  if (m_config.worker_nice != 0) ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), m_config.worker_nice);
  const std::string worker = m_queue.bootId() + "/w" + std::to_string(index);
  while (!m_stopping) {
    std::uint64_t seen = 0;  // read before the claim: a notify during it is not missed
    {
      std::lock_guard lock(m_mutex);
      seen = m_notified;
    }
    std::optional<queue::Lease> lease;
    try {
      lease = m_queue.claim(worker, m_config.lease_s);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "poreflowd: %s: cannot claim a job: %s\n", worker.c_str(), e.what());
    }
    if (lease) {
      try {
        runLease(*lease);
      } catch (const std::exception& e) {  // a worker never takes the process down
        std::fprintf(stderr, "poreflowd: %s: job %lld: %s\n", worker.c_str(), static_cast<long long>(lease->job_id),
                     e.what());
      }
      continue;
    }
    std::unique_lock lock(m_mutex);
    m_wake.wait_for(lock, std::chrono::duration<double>(m_config.idle_poll_s),
                    [this, seen] { return m_stopping.load() || m_notified != seen; });
  }
}

/// Registers the running job's cancel flag for stop(), for the life of the object.
class WorkerPool::Running {
 public:
  Running(WorkerPool& pool, std::int64_t job_id) : m_pool(pool), m_job_id(job_id) {
    std::lock_guard lock(m_pool.m_mutex);
    if (m_pool.m_stopping) cancel = true;
    m_pool.m_cancel[job_id] = &cancel;
  }
  ~Running() {
    std::lock_guard lock(m_pool.m_mutex);
    m_pool.m_cancel.erase(m_job_id);
  }
  Running(const Running&) = delete;
  Running& operator=(const Running&) = delete;
  std::atomic<bool> cancel{false};
  bool lost = false;  ///< the queue says another attempt owns the job now
  JobProgress last;

 private:
  WorkerPool& m_pool;
  std::int64_t m_job_id;
};

JobHooks WorkerPool::hooksFor(const queue::Lease& lease, jobdir::JobDirectory& dir, Running& run) {
  JobHooks hooks;
  hooks.cancel = &run.cancel;
  auto last_beat = std::make_shared<Clock::time_point>(Clock::now() - std::chrono::hours(1));
  hooks.progress = [this, &lease, &dir, &run, last_beat](const JobProgress& p) {
    run.last = p;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - *last_beat).count() < m_config.heartbeat_every_s &&
        p.phase != JobPhase::Done)
      return;
    *last_beat = now;
    const nlohmann::json j = p.toJson();
    try {
      const queue::LeaseStatus status = m_queue.heartbeat(lease, j, m_config.lease_s);
      if (status != queue::LeaseStatus::Held) run.cancel = true;
      run.lost = run.lost || status == queue::LeaseStatus::Lost;
    } catch (const store::StoreError& e) {
      // A store that is briefly unwritable must not fail a job that may have run for hours:
      // the next heartbeat tries again (the lease outlasts many of them).
      std::fprintf(stderr, "poreflowd: job %lld: heartbeat not stored: %s\n", static_cast<long long>(lease.job_id),
                   e.what());
    }
    try {
      dir.appendLog(j.dump());
    } catch (const std::exception&) {  // the log is a convenience; the database has the progress
    }
  };
  hooks.checkpoint = [this, &lease, &dir, &run](const std::string& bytes) {
    dir.writeCheckpoint(bytes);
    const auto rel = fs::path("jobs") / std::to_string(lease.job_id) / "checkpoint.pfjob";
    if (!m_queue.recordCheckpoint(lease, rel.string(), run.last.sim_time_s, fnv1a64Hex(bytes))) {
      run.lost = true;
      run.cancel = true;
    }
  };
  hooks.warning = [&lease](const std::string& w) {
    std::fprintf(stderr, "poreflowd: job %lld: %s\n", static_cast<long long>(lease.job_id), w.c_str());
  };
  if (m_config.reuse_fills) hooks.fills = jobdir::FillCache(m_config.data_dir / "fills").store();
  return hooks;
}

void WorkerPool::complete(const queue::Lease& lease, jobdir::JobDirectory& dir, const JobRun& run) {
  dir.writeResult(run.result, run.series);
  const fs::path rel = fs::path("jobs") / std::to_string(lease.job_id);
  queue::ResultRow row = queue::ResultRow::fromDocument(run.result);
  row.result_path = (rel / "result.json").string();
  row.series_path = (rel / "series.json").string();
  row.result_hash = fileHash(dir.resultFile());
  row.series_hash = fileHash(dir.seriesFile());
  m_queue.complete(lease, row);
}

void WorkerPool::runLease(const queue::Lease& lease) {
  Running running(*this, lease.job_id);
  try {
    const JobSpec spec = parseJobSpec(lease.spec);
    jobdir::JobDirectory dir(m_config.data_dir / "jobs" / std::to_string(lease.job_id));
    if (!lease.resume && dir.hasCheckpoint()) fs::remove(dir.checkpointFile());  // a fresh start
    if (!dir.storedSpec()) dir.writeJob(spec);
    const std::optional<std::string> resume = lease.resume ? dir.readCheckpoint() : std::nullopt;

    RunOptions options;
    options.threads = m_config.threads_per_job;
    options.checkpoint_every_s = m_config.checkpoint_every_s;
    options.progress_every_s = std::min(1.0, m_config.heartbeat_every_s);
    const JobRun run = runJob(spec, options, hooksFor(lease, dir, running), resume);
    if (running.lost) return;  // another attempt owns the job now
    if (!run.completed)
      m_queue.stopped(lease, run.checkpointed ? std::optional<double>(running.last.sim_time_s) : std::nullopt);
    else complete(lease, dir, run);
  } catch (const jobdir::JobDirectoryBusy& e) {
    // An older run still holds the directory (an attempt the queue declared lost is still
    // going): leave the job to it, and do not claim it again before a growing wait.
    const auto wait_s = m_queue.defer(lease, std::string("job directory busy: ") + e.what(), m_config.busy_backoff_s,
                                      m_config.busy_backoff_max_s);
    std::fprintf(stderr, "poreflowd: job %lld: %s; back in the queue in %.0f s\n", static_cast<long long>(lease.job_id),
                 e.what(), wait_s.value_or(0.0));
  } catch (const std::exception& e) {
    if (!running.lost) m_queue.fail(lease, e.what());
  }
}

}  // namespace poreflow::workers
