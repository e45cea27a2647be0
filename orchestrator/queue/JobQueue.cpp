#include "orchestrator/queue/JobQueue.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace poreflow::queue {

using json = nlohmann::json;
using store::Statement;
using store::Transaction;

bool isJobState(std::string_view name) {
  return std::find(std::begin(kJobStates), std::end(kJobStates), name) != std::end(kJobStates);
}

double systemSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

namespace {
std::optional<double> optNumber(const json& j, const char* key) {
  if (j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return std::nullopt;
}
}  // namespace

ResultRow ResultRow::fromDocument(const json& r) {
  ResultRow row;
  row.state = r.at("state").get<std::string>();
  const json& c = r.at("clogs");
  row.alpha = optNumber(c, "alpha");
  if (c.contains("alpha_ci") && c["alpha_ci"].is_array()) {
    row.alpha_lo = c["alpha_ci"][0].get<double>();
    row.alpha_hi = c["alpha_ci"][1].get<double>();
  }
  row.mean_avalanche = optNumber(c, "mean_avalanche_size");
  row.n_clogs = c.at("n_clogs").get<std::int64_t>();
  row.n_exits = r.at("exits").at("count").get<std::int64_t>();
  row.Fr_m = optNumber(r.at("flow_rate"), "Fr_m");
  row.Q_mean_kg_per_s = optNumber(r.at("flow_rate"), "Q_mean_kg_per_s");
  row.t_end_s = r.at("window").at("t_end_s").get<double>();
  return row;
}

JobQueue::JobQueue(store::Database& writer, std::string boot_id, Clock clock)
    : m_db(writer), m_boot_id(std::move(boot_id)), m_clock(std::move(clock)) {}

void JobQueue::publishState(std::int64_t job_id, const char* state) {
  ++m_state_version;
  m_events.publish({{"type", "job"}, {"job_id", job_id}, {"state", state}});
}

Submitted JobQueue::submit(const Submission& s) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  const double now = m_clock();
  Submitted out;
  m_db.prepare("INSERT INTO sweeps (name, request, priority, created_at) VALUES (?, ?, ?, ?)")
      .bind(1, s.name)
      .bind(2, s.request.dump())
      .bind(3, s.priority)
      .bind(4, now)
      .run();
  out.sweep_id = m_db.lastInsertId();
  Statement find = m_db.prepare("SELECT id, state FROM jobs WHERE spec_hash = ?");
  Statement insert = m_db.prepare(
      "INSERT INTO jobs (spec_hash, spec, D_over_dp, mu_s, e, Lx_mm, packing_seed, state, priority, created_at, "
      "planned_particle_steps, study_setup_hash) VALUES (?, ?, ?, ?, ?, ?, ?, 'queued', ?, ?, ?, ?)");
  Statement setup = m_db.prepare("INSERT OR IGNORE INTO study_setups (hash, setup) VALUES (?, ?)");
  Statement requeue = m_db.prepare(
      "UPDATE jobs SET state = 'queued', cancel_requested = 0, priority = MAX(priority, ?2) WHERE id = ?1");
  Statement raise = m_db.prepare("UPDATE jobs SET priority = MAX(priority, ?2) WHERE id = ?1");
  Statement link = m_db.prepare("INSERT OR IGNORE INTO sweep_jobs (sweep_id, job_id) VALUES (?, ?)");
  for (const NewJob& j : s.jobs) {
    find.reset();
    find.bind(1, j.spec_hash);
    std::int64_t id = 0;
    if (find.step()) {
      id = find.getInt(0);
      const std::string state = find.getText(1);
      Statement& change = state == "cancelled" ? requeue : raise;
      change.reset();
      change.bind(1, id).bind(2, s.priority).run();
      (state == "done" ? out.reused : out.attached) += 1;
    } else {
      if (j.study_setup_hash.empty()) throw std::invalid_argument("a job without its study setup: " + j.spec_hash);
      setup.reset();
      setup.bind(1, j.study_setup_hash).bind(2, j.study_setup.dump()).run();
      insert.reset();
      insert.bind(1, j.spec_hash)
          .bind(2, j.spec.dump())
          .bind(3, j.D_over_dp)
          .bind(4, j.mu_s)
          .bind(5, j.e)
          .bind(6, j.Lx_mm)
          .bind(7, j.packing_seed)
          .bind(8, s.priority)
          .bind(9, now)
          .bind(10, j.planned_particle_steps)
          .bind(11, j.study_setup_hash)
          .run();
      id = m_db.lastInsertId();
      ++out.created;
    }
    link.reset();
    link.bind(1, out.sweep_id).bind(2, id).run();
    out.job_ids.push_back(id);
  }
  tx.commit();
  ++m_state_version;
  m_events.publish({{"type", "sweep"}, {"sweep_id", out.sweep_id}, {"job_ids", out.job_ids}});
  return out;
}

std::optional<std::string> JobQueue::probeWrite(double every_s) {
  std::lock_guard probe(m_probe_mutex);
  const double now = m_clock();
  if (now - m_probe_at < every_s) return m_probe_error;
  m_probe_at = now;
  try {
    std::lock_guard lock(m_mutex);
    Transaction tx(m_db);
    m_db.prepare(
            "INSERT INTO daemon_runs (boot_id, started_at, written_at) VALUES (?1, ?2, ?2) "
            "ON CONFLICT (boot_id) DO UPDATE SET written_at = ?2")
        .bind(1, m_boot_id)
        .bind(2, now)
        .run();
    tx.commit();
    m_probe_error.reset();
  } catch (const std::exception& e) {
    m_probe_error = e.what();
  }
  return m_probe_error;
}

int JobQueue::backfillStudySetups(const SetupOf& setup_of) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  std::vector<std::pair<std::int64_t, std::string>> missing;
  Statement find = m_db.prepare("SELECT id, spec FROM jobs WHERE study_setup_hash IS NULL");
  while (find.step()) missing.emplace_back(find.getInt(0), find.getText(1));
  find.run();
  Statement setup = m_db.prepare("INSERT OR IGNORE INTO study_setups (hash, setup) VALUES (?, ?)");
  Statement name = m_db.prepare("UPDATE jobs SET study_setup_hash = ? WHERE id = ?");
  int given = 0;
  for (const auto& [id, spec] : missing) {
    const auto s = setup_of(json::parse(spec));
    if (!s) continue;
    setup.reset();
    setup.bind(1, s->first).bind(2, s->second.dump()).run();
    name.reset();
    name.bind(1, s->first).bind(2, id).run();
    ++given;
  }
  tx.commit();
  if (given > 0) ++m_state_version;
  return given;
}

std::optional<Lease> JobQueue::claim(const std::string& worker, double lease_s) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  const double now = m_clock();
  Statement take = m_db.prepare(
      "UPDATE jobs SET state = 'running', lease_owner = ?1, lease_expires_at = ?2, boot_id = ?3, heartbeat_at = ?4 "
      "WHERE id = (SELECT id FROM jobs WHERE state IN ('queued', 'lost') AND (not_before IS NULL OR not_before <= ?4) "
      "ORDER BY priority DESC, id LIMIT 1) "
      "RETURNING id, spec, checkpoint_path IS NOT NULL AND fresh_requested = 0");
  take.bind(1, worker).bind(2, now + lease_s).bind(3, m_boot_id).bind(4, now);
  if (!take.step()) return std::nullopt;
  Lease lease;
  lease.job_id = take.getInt(0);
  lease.spec = json::parse(take.getText(1));
  lease.resume = take.getInt(2) != 0;
  take.run();
  m_db.prepare("INSERT INTO attempts (job_id, worker, boot_id, started_at) VALUES (?, ?, ?, ?)")
      .bind(1, lease.job_id)
      .bind(2, worker)
      .bind(3, m_boot_id)
      .bind(4, now)
      .run();
  lease.attempt_id = m_db.lastInsertId();
  m_db.prepare("UPDATE jobs SET attempt_id = ? WHERE id = ?").bind(1, lease.attempt_id).bind(2, lease.job_id).run();
  if (!lease.resume)  // a fresh start was asked for: the old checkpoint no longer counts
    m_db.prepare(
            "UPDATE jobs SET fresh_requested = 0, checkpoint_path = NULL, checkpoint_hash = NULL, "
            "sim_time_s = NULL WHERE id = ?")
        .bind(1, lease.job_id)
        .run();
  tx.commit();
  publishState(lease.job_id, "running");
  return lease;
}

LeaseStatus JobQueue::heartbeat(const Lease& lease, const json& progress, double lease_s) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  const double now = m_clock();
  Statement beat = m_db.prepare(
      "UPDATE jobs SET heartbeat_at = ?1, lease_expires_at = ?2, progress = ?3 WHERE id = ?4 AND state = 'running' "
      "AND attempt_id = ?5 RETURNING cancel_requested");
  beat.bind(1, now).bind(2, now + lease_s).bind(3, progress.dump()).bind(4, lease.job_id).bind(5, lease.attempt_id);
  if (!beat.step()) return LeaseStatus::Lost;
  const bool cancel = beat.getInt(0) != 0;
  beat.run();
  tx.commit();
  m_events.publish({{"type", "job"}, {"job_id", lease.job_id}, {"state", "running"}, {"progress", progress}});
  return cancel ? LeaseStatus::CancelRequested : LeaseStatus::Held;
}

bool JobQueue::holds(const Lease& lease) {
  Statement q = m_db.prepare("SELECT 1 FROM jobs WHERE id = ? AND state = 'running' AND attempt_id = ?");
  q.bind(1, lease.job_id).bind(2, lease.attempt_id);
  const bool held = q.step();
  q.run();
  return held;
}

bool JobQueue::recordCheckpoint(const Lease& lease, const std::string& path, double sim_time_s,
                                const std::string& hash) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  m_db.prepare(
          "UPDATE jobs SET checkpoint_path = ?, sim_time_s = ?, checkpoint_hash = ? WHERE id = ? "
          "AND state = 'running' AND attempt_id = ?")
      .bind(1, path)
      .bind(2, sim_time_s)
      .bind(3, hash)
      .bind(4, lease.job_id)
      .bind(5, lease.attempt_id)
      .run();
  const bool held = m_db.changes() > 0;
  tx.commit();
  return held;
}

void JobQueue::endAttempt(const Lease& lease, const char* outcome, std::optional<double> sim_time_s,
                          const std::optional<std::string>& error) {
  m_db.prepare("UPDATE attempts SET ended_at = ?, outcome = ?, sim_time_s = ?, error = ? WHERE id = ?")
      .bind(1, m_clock())
      .bind(2, outcome)
      .bind(3, sim_time_s)
      .bind(4, error)
      .bind(5, lease.attempt_id)
      .run();
}

bool JobQueue::complete(const Lease& lease, const ResultRow& r) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  if (!holds(lease)) return false;
  const double now = m_clock();
  m_db.prepare(
          "INSERT OR IGNORE INTO results (job_id, state, alpha, alpha_lo, alpha_hi, n_clogs, n_exits, mean_avalanche, "
          "Fr_m, Q_mean_kg_per_s, t_end_s, result_path, result_hash, series_path, series_hash, stored_at) "
          "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
      .bind(1, lease.job_id)
      .bind(2, r.state)
      .bind(3, r.alpha)
      .bind(4, r.alpha_lo)
      .bind(5, r.alpha_hi)
      .bind(6, r.n_clogs)
      .bind(7, r.n_exits)
      .bind(8, r.mean_avalanche)
      .bind(9, r.Fr_m)
      .bind(10, r.Q_mean_kg_per_s)
      .bind(11, r.t_end_s)
      .bind(12, r.result_path)
      .bind(13, r.result_hash)
      .bind(14, r.series_path)
      .bind(15, r.series_hash)
      .bind(16, now)
      .run();
  if (m_db.changes() != 1) return false;  // a result is stored once: a job done is never running again
  endAttempt(lease, "done", r.t_end_s, std::nullopt);
  m_db.prepare(
          "UPDATE jobs SET state = 'done', lease_owner = NULL, lease_expires_at = NULL, error = NULL, "
          "deferrals = 0, not_before = NULL, finished_at = ? WHERE id = ?")
      .bind(1, now)
      .bind(2, lease.job_id)
      .run();
  tx.commit();
  publishState(lease.job_id, "done");
  return true;
}

bool JobQueue::fail(const Lease& lease, const std::string& error) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  if (!holds(lease)) return false;
  endAttempt(lease, "failed", std::nullopt, error);
  m_db.prepare(
          "UPDATE jobs SET state = 'failed', error = ?, lease_owner = NULL, lease_expires_at = NULL, "
          "finished_at = ? WHERE id = ?")
      .bind(1, error)
      .bind(2, m_clock())
      .bind(3, lease.job_id)
      .run();
  tx.commit();
  publishState(lease.job_id, "failed");
  return true;
}

bool JobQueue::stopped(const Lease& lease, std::optional<double> sim_time_s) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  if (!holds(lease)) return false;
  Statement state = m_db.prepare("SELECT cancel_requested FROM jobs WHERE id = ?");
  state.bind(1, lease.job_id);
  state.step();
  const bool cancelled = state.getInt(0) != 0;
  state.run();
  const char* next = cancelled ? "cancelled" : "queued";
  endAttempt(lease, cancelled ? "cancelled" : "stopped", sim_time_s, std::nullopt);
  m_db.prepare("UPDATE jobs SET state = ?, lease_owner = NULL, lease_expires_at = NULL WHERE id = ?")
      .bind(1, next)
      .bind(2, lease.job_id)
      .run();
  tx.commit();
  publishState(lease.job_id, next);
  return true;
}

std::optional<double> JobQueue::defer(const Lease& lease, const std::string& reason, double base_s, double max_s) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  if (!holds(lease)) return std::nullopt;
  Statement q = m_db.prepare("SELECT deferrals FROM jobs WHERE id = ?");
  q.bind(1, lease.job_id);
  q.step();
  const auto deferrals = q.getInt(0);
  q.run();
  const double wait_s =
      std::min(max_s, base_s * std::pow(2.0, static_cast<double>(std::min<std::int64_t>(deferrals, 30))));
  endAttempt(lease, "stopped", std::nullopt, reason);
  m_db.prepare(
          "UPDATE jobs SET state = 'queued', lease_owner = NULL, lease_expires_at = NULL, not_before = ?, "
          "deferrals = deferrals + 1 WHERE id = ?")
      .bind(1, m_clock() + wait_s)
      .bind(2, lease.job_id)
      .run();
  tx.commit();
  publishState(lease.job_id, "queued");
  return wait_s;
}

int JobQueue::requeueLost() {
  std::vector<std::int64_t> lost_ids;
  {
    std::lock_guard lock(m_mutex);
    Transaction tx(m_db);
    const double now = m_clock();
    const char* lost = "state = 'running' AND (boot_id IS NOT ?1 OR lease_expires_at < ?2)";
    m_db.prepare(std::string("UPDATE attempts SET ended_at = ?2, outcome = 'lost' WHERE ended_at IS NULL AND id IN "
                             "(SELECT attempt_id FROM jobs WHERE ") +
                 lost + ")")
        .bind(1, m_boot_id)
        .bind(2, now)
        .run();
    Statement mark =
        m_db.prepare(std::string("UPDATE jobs SET state = 'lost', lease_owner = NULL, lease_expires_at = NULL WHERE ") +
                     lost + " RETURNING id");
    mark.bind(1, m_boot_id).bind(2, now);
    while (mark.step()) lost_ids.push_back(mark.getInt(0));
    tx.commit();
  }
  for (const auto id : lost_ids) publishState(id, "lost");
  if (!lost_ids.empty()) m_events.publish({{"type", "lost"}, {"jobs", lost_ids.size()}, {"job_ids", lost_ids}});
  return static_cast<int>(lost_ids.size());
}

int JobQueue::cancelLocked(const std::vector<std::int64_t>& ids, std::vector<std::int64_t>& now_cancelled) {
  Statement stop = m_db.prepare(
      "UPDATE jobs SET state = 'cancelled', finished_at = ?2 WHERE id = ?1 AND state IN ('queued', 'lost')");
  Statement request = m_db.prepare("UPDATE jobs SET cancel_requested = 1 WHERE id = ? AND state = 'running'");
  int n = 0;
  for (const auto id : ids) {
    stop.reset();
    stop.bind(1, id).bind(2, m_clock()).run();
    if (m_db.changes() > 0) {
      now_cancelled.push_back(id);
      ++n;
      continue;
    }
    request.reset();
    request.bind(1, id).run();
    n += m_db.changes();
  }
  return n;
}

void JobQueue::retryLocked(const std::vector<std::int64_t>& ids, bool fresh, std::vector<std::int64_t>& retried) {
  Statement requeue = m_db.prepare(
      "UPDATE jobs SET state = 'queued', error = NULL, cancel_requested = 0, finished_at = NULL, not_before = NULL, "
      "deferrals = 0, fresh_requested = ?2 WHERE id = ?1 AND state IN ('failed', 'lost', 'cancelled')");
  for (const auto id : ids) {
    requeue.reset();
    requeue.bind(1, id).bind(2, fresh ? 1 : 0).run();
    if (m_db.changes() > 0) retried.push_back(id);
  }
}

std::vector<std::int64_t> JobQueue::sweepJobs(std::int64_t sweep_id) {
  std::vector<std::int64_t> ids;
  Statement q = m_db.prepare("SELECT job_id FROM sweep_jobs WHERE sweep_id = ? ORDER BY job_id");
  q.bind(1, sweep_id);
  while (q.step()) ids.push_back(q.getInt(0));
  return ids;
}

int JobQueue::cancelJobs(const std::function<std::vector<std::int64_t>()>& ids) {
  std::vector<std::int64_t> now_cancelled;
  int n = 0;
  {
    std::lock_guard lock(m_mutex);
    Transaction tx(m_db);
    n = cancelLocked(ids(), now_cancelled);
    tx.commit();
  }
  for (const auto id : now_cancelled) publishState(id, "cancelled");
  return n;
}

int JobQueue::retryJobs(const std::function<std::vector<std::int64_t>()>& ids, bool fresh) {
  std::vector<std::int64_t> retried;
  {
    std::lock_guard lock(m_mutex);
    Transaction tx(m_db);
    retryLocked(ids(), fresh, retried);
    tx.commit();
  }
  for (const auto id : retried) publishState(id, "queued");
  return static_cast<int>(retried.size());
}

std::optional<int> JobQueue::deleteSweep(std::int64_t sweep_id) {
  std::vector<std::int64_t> now_cancelled;
  int n = 0;
  {
    std::lock_guard lock(m_mutex);
    Transaction tx(m_db);
    Statement known = m_db.prepare("SELECT 1 FROM sweeps WHERE id = ?");
    known.bind(1, sweep_id);
    if (!known.step()) return std::nullopt;
    known.run();
    std::vector<std::int64_t> own;
    Statement q = m_db.prepare(
        "SELECT job_id FROM sweep_jobs s WHERE sweep_id = ?1 AND NOT EXISTS "
        "(SELECT 1 FROM sweep_jobs o WHERE o.job_id = s.job_id AND o.sweep_id != ?1)");
    q.bind(1, sweep_id);
    while (q.step()) own.push_back(q.getInt(0));
    n = cancelLocked(own, now_cancelled);
    m_db.prepare("DELETE FROM sweep_jobs WHERE sweep_id = ?").bind(1, sweep_id).run();
    m_db.prepare("DELETE FROM sweeps WHERE id = ?").bind(1, sweep_id).run();
    tx.commit();
  }
  ++m_state_version;
  for (const auto id : now_cancelled) publishState(id, "cancelled");
  m_events.publish({{"type", "sweep"}, {"sweep_id", sweep_id}, {"deleted", true}});
  return n;
}

bool JobQueue::cancel(std::int64_t job_id) {
  return cancelJobs([&] { return std::vector<std::int64_t>{job_id}; }) > 0;
}

int JobQueue::cancelSweep(std::int64_t sweep_id) {
  return cancelJobs([&] { return sweepJobs(sweep_id); });
}

bool JobQueue::retry(std::int64_t job_id, bool fresh) {
  return retryJobs([&] { return std::vector<std::int64_t>{job_id}; }, fresh) > 0;
}

int JobQueue::retrySweep(std::int64_t sweep_id, bool fresh) {
  return retryJobs([&] { return sweepJobs(sweep_id); }, fresh);
}

}  // namespace poreflow::queue
