#include "orchestrator/workers/WorkerPool.hpp"

#include <chrono>
#include <fstream>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/experiment/Experiment.hpp"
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
}

WorkerPool::~WorkerPool() { stop(); }

void WorkerPool::notify() { m_wake.notify_all(); }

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

void WorkerPool::loop(int index) {
  const std::string worker = m_queue.bootId() + "/w" + std::to_string(index);
  while (!m_stopping) {
    std::optional<queue::Lease> lease;
    try {
      lease = m_queue.claim(worker, m_config.lease_s);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "poreflowd: %s: cannot claim a job: %s\n", worker.c_str(), e.what());
    }
    if (lease) {
      runLease(*lease);
      continue;
    }
    std::unique_lock lock(m_mutex);
    m_wake.wait_for(lock, std::chrono::duration<double>(m_config.idle_poll_s), [this] { return m_stopping.load(); });
  }
}

void WorkerPool::runLease(const queue::Lease& lease) {
  std::atomic<bool> cancel{false};
  {
    std::lock_guard lock(m_mutex);
    if (m_stopping) cancel = true;
    m_cancel[lease.job_id] = &cancel;
  }
  struct Unregister {
    WorkerPool* pool;
    std::int64_t id;
    ~Unregister() {
      std::lock_guard lock(pool->m_mutex);
      pool->m_cancel.erase(id);
    }
  } unregister{this, lease.job_id};

  const fs::path rel = fs::path("jobs") / std::to_string(lease.job_id);
  bool lost = false;
  JobProgress last;
  try {
    const JobSpec spec = parseJobSpec(lease.spec);
    jobdir::JobDirectory dir(m_config.data_dir / rel);
    if (!lease.resume && dir.hasCheckpoint()) fs::remove(dir.checkpointFile());  // a fresh start
    if (!dir.storedSpec()) dir.writeJob(spec);
    const std::optional<std::string> resume = lease.resume ? dir.readCheckpoint() : std::nullopt;

    RunOptions options;
    options.threads = m_config.threads_per_job;
    options.checkpoint_every_s = m_config.checkpoint_every_s;
    options.progress_every_s = std::min(1.0, m_config.heartbeat_every_s);
    JobHooks hooks;
    hooks.cancel = &cancel;
    auto last_beat = Clock::now() - std::chrono::hours(1);
    hooks.progress = [&](const JobProgress& p) {
      last = p;
      const auto now = Clock::now();
      if (std::chrono::duration<double>(now - last_beat).count() < m_config.heartbeat_every_s &&
          p.phase != JobPhase::Done)
        return;
      last_beat = now;
      const nlohmann::json j = p.toJson();
      try {
        const queue::LeaseStatus status = m_queue.heartbeat(lease, j, m_config.lease_s);
        if (status != queue::LeaseStatus::Held) cancel = true;
        lost = lost || status == queue::LeaseStatus::Lost;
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
    hooks.checkpoint = [&](const std::string& bytes) {
      dir.writeCheckpoint(bytes);
      m_queue.recordCheckpoint(lease, (rel / "checkpoint.pfjob").string(), last.sim_time_s, fnv1a64Hex(bytes));
    };
    hooks.warning = [&](const std::string& w) {
      std::fprintf(stderr, "poreflowd: job %lld: %s\n", static_cast<long long>(lease.job_id), w.c_str());
    };
    const JobRun run = runJob(spec, options, hooks, resume);
    if (lost) return;  // another attempt owns the job now
    if (!run.completed) {
      m_queue.stopped(lease, run.checkpointed ? std::optional<double>(last.sim_time_s) : std::nullopt);
      return;
    }
    dir.writeResult(run.result, run.series);
    queue::ResultRow row = queue::ResultRow::fromDocument(run.result);
    row.result_path = (rel / "result.json").string();
    row.series_path = (rel / "series.json").string();
    row.result_hash = fileHash(dir.resultFile());
    row.series_hash = fileHash(dir.seriesFile());
    m_queue.complete(lease, row);
  } catch (const jobdir::JobDirectoryBusy& e) {
    // Another run holds the directory (an attempt the queue thinks lost is still going): leave
    // the job to it and to the lease expiry.
    std::fprintf(stderr, "poreflowd: job %lld: %s\n", static_cast<long long>(lease.job_id), e.what());
    m_queue.stopped(lease, std::nullopt);
  } catch (const std::exception& e) {
    if (!lost) m_queue.fail(lease, e.what());
  }
}

}  // namespace poreflow::workers
