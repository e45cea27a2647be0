#include "orchestrator/queue/JobQueue.hpp"

#include <chrono>

namespace poreflow::queue {

using json = nlohmann::json;
using store::Statement;
using store::Transaction;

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
      .bind(1, s.name).bind(2, s.request.dump()).bind(3, s.priority).bind(4, now).run();
  out.sweep_id = m_db.lastInsertId();
  Statement find = m_db.prepare("SELECT id, state FROM jobs WHERE spec_hash = ?");
  Statement insert = m_db.prepare(
      "INSERT INTO jobs (spec_hash, spec, D_over_dp, mu_s, e, Lx_mm, packing_seed, state, priority, created_at, "
      "planned_particle_steps) VALUES (?, ?, ?, ?, ?, ?, ?, 'queued', ?, ?, ?)");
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
      insert.reset();
      insert.bind(1, j.spec_hash).bind(2, j.spec.dump()).bind(3, j.D_over_dp).bind(4, j.mu_s).bind(5, j.e)
          .bind(6, j.Lx_mm).bind(7, j.packing_seed).bind(8, s.priority).bind(9, now)
          .bind(10, j.planned_particle_steps).run();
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

std::optional<Lease> JobQueue::claim(const std::string& worker, double lease_s) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  const double now = m_clock();
  Statement take = m_db.prepare(
      "UPDATE jobs SET state = 'running', lease_owner = ?1, lease_expires_at = ?2, boot_id = ?3, heartbeat_at = ?4 "
      "WHERE id = (SELECT id FROM jobs WHERE state IN ('queued', 'lost') ORDER BY priority DESC, id LIMIT 1) "
      "RETURNING id, spec, checkpoint_path IS NOT NULL AND fresh_requested = 0");
  take.bind(1, worker).bind(2, now + lease_s).bind(3, m_boot_id).bind(4, now);
  if (!take.step()) return std::nullopt;
  Lease lease;
  lease.job_id = take.getInt(0);
  lease.spec = json::parse(take.getText(1));
  lease.resume = take.getInt(2) != 0;
  take.run();
  m_db.prepare("INSERT INTO attempts (job_id, worker, boot_id, started_at) VALUES (?, ?, ?, ?)")
      .bind(1, lease.job_id).bind(2, worker).bind(3, m_boot_id).bind(4, now).run();
  lease.attempt_id = m_db.lastInsertId();
  if (!lease.resume)  // a fresh start was asked for: the old checkpoint no longer counts
    m_db.prepare("UPDATE jobs SET fresh_requested = 0, checkpoint_path = NULL, checkpoint_hash = NULL, "
                 "sim_time_s = NULL WHERE id = ?")
        .bind(1, lease.job_id).run();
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
      "AND boot_id = ?5 AND (SELECT MAX(id) FROM attempts WHERE job_id = ?4) = ?6 RETURNING cancel_requested");
  beat.bind(1, now).bind(2, now + lease_s).bind(3, progress.dump()).bind(4, lease.job_id).bind(5, m_boot_id)
      .bind(6, lease.attempt_id);
  if (!beat.step()) return LeaseStatus::Lost;
  const bool cancel = beat.getInt(0) != 0;
  beat.run();
  tx.commit();
  m_events.publish({{"type", "job"}, {"job_id", lease.job_id}, {"state", "running"}, {"progress", progress}});
  return cancel ? LeaseStatus::CancelRequested : LeaseStatus::Held;
}

void JobQueue::recordCheckpoint(const Lease& lease, const std::string& path, double sim_time_s,
                                const std::string& hash) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  m_db.prepare("UPDATE jobs SET checkpoint_path = ?, sim_time_s = ?, checkpoint_hash = ? WHERE id = ?")
      .bind(1, path).bind(2, sim_time_s).bind(3, hash).bind(4, lease.job_id).run();
  tx.commit();
}

void JobQueue::endAttempt(const Lease& lease, const char* outcome, std::optional<double> sim_time_s,
                          const std::optional<std::string>& error) {
  m_db.prepare("UPDATE attempts SET ended_at = ?, outcome = ?, sim_time_s = ?, error = ? WHERE id = ?")
      .bind(1, m_clock()).bind(2, outcome).bind(3, sim_time_s).bind(4, error).bind(5, lease.attempt_id).run();
}

bool JobQueue::complete(const Lease& lease, const ResultRow& r) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  const double now = m_clock();
  m_db.prepare(
          "INSERT OR IGNORE INTO results (job_id, state, alpha, alpha_lo, alpha_hi, n_clogs, n_exits, mean_avalanche, "
          "Fr_m, Q_mean_kg_per_s, t_end_s, result_path, result_hash, series_path, series_hash, stored_at) "
          "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
      .bind(1, lease.job_id).bind(2, r.state).bind(3, r.alpha).bind(4, r.alpha_lo).bind(5, r.alpha_hi)
      .bind(6, r.n_clogs).bind(7, r.n_exits).bind(8, r.mean_avalanche).bind(9, r.Fr_m).bind(10, r.Q_mean_kg_per_s)
      .bind(11, r.t_end_s).bind(12, r.result_path).bind(13, r.result_hash).bind(14, r.series_path)
      .bind(15, r.series_hash).bind(16, now).run();
  const bool stored = m_db.changes() == 1;
  endAttempt(lease, "done", r.t_end_s, std::nullopt);
  if (stored)
    m_db.prepare("UPDATE jobs SET state = 'done', lease_owner = NULL, lease_expires_at = NULL, error = NULL, "
                 "finished_at = ? WHERE id = ?")
        .bind(1, now).bind(2, lease.job_id).run();
  tx.commit();
  if (stored) publishState(lease.job_id, "done");
  return stored;
}

void JobQueue::fail(const Lease& lease, const std::string& error) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  endAttempt(lease, "failed", std::nullopt, error);
  m_db.prepare("UPDATE jobs SET state = 'failed', error = ?, lease_owner = NULL, lease_expires_at = NULL, "
               "finished_at = ? WHERE id = ? AND state = 'running'")
      .bind(1, error).bind(2, m_clock()).bind(3, lease.job_id).run();
  const bool changed = m_db.changes() > 0;
  tx.commit();
  if (changed) publishState(lease.job_id, "failed");
}

void JobQueue::stopped(const Lease& lease, std::optional<double> sim_time_s) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  Statement state = m_db.prepare("SELECT cancel_requested FROM jobs WHERE id = ? AND state = 'running'");
  state.bind(1, lease.job_id);
  const bool running = state.step();
  const bool cancelled = running && state.getInt(0) != 0;
  state.run();
  endAttempt(lease, cancelled ? "cancelled" : "stopped", sim_time_s, std::nullopt);
  if (running)
    m_db.prepare("UPDATE jobs SET state = ?, lease_owner = NULL, lease_expires_at = NULL WHERE id = ?")
        .bind(1, cancelled ? "cancelled" : "queued").bind(2, lease.job_id).run();
  tx.commit();
  if (running) publishState(lease.job_id, cancelled ? "cancelled" : "queued");
}

int JobQueue::requeueLost() {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  const double now = m_clock();
  const char* lost = "state = 'running' AND (boot_id IS NOT ?1 OR lease_expires_at < ?2)";
  m_db.prepare(std::string("UPDATE attempts SET ended_at = ?2, outcome = 'lost' WHERE ended_at IS NULL AND job_id IN "
                           "(SELECT id FROM jobs WHERE ") + lost + ")")
      .bind(1, m_boot_id).bind(2, now).run();
  m_db.prepare(std::string("UPDATE jobs SET state = 'lost', lease_owner = NULL, lease_expires_at = NULL WHERE ") + lost)
      .bind(1, m_boot_id).bind(2, now).run();
  const int n = m_db.changes();
  tx.commit();
  if (n > 0) {
    ++m_state_version;
    m_events.publish({{"type", "lost"}, {"jobs", n}});
  }
  return n;
}

bool JobQueue::cancel(std::int64_t job_id) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  m_db.prepare("UPDATE jobs SET state = 'cancelled', finished_at = ?2 WHERE id = ?1 AND state IN ('queued', 'lost')")
      .bind(1, job_id).bind(2, m_clock()).run();
  const int now_cancelled = m_db.changes();
  int n = now_cancelled;
  m_db.prepare("UPDATE jobs SET cancel_requested = 1 WHERE id = ? AND state = 'running'").bind(1, job_id).run();
  n += m_db.changes();
  tx.commit();
  if (now_cancelled) publishState(job_id, "cancelled");
  return n > 0;
}

std::vector<std::int64_t> JobQueue::sweepJobs(std::int64_t sweep_id) {
  std::vector<std::int64_t> ids;
  std::lock_guard lock(m_mutex);
  Statement q = m_db.prepare("SELECT job_id FROM sweep_jobs WHERE sweep_id = ?");
  q.bind(1, sweep_id);
  while (q.step()) ids.push_back(q.getInt(0));
  return ids;
}

int JobQueue::cancelSweep(std::int64_t sweep_id) {
  int n = 0;
  for (const auto id : sweepJobs(sweep_id)) n += cancel(id);
  return n;
}

int JobQueue::retrySweep(std::int64_t sweep_id, bool fresh) {
  int n = 0;
  for (const auto id : sweepJobs(sweep_id)) n += retry(id, fresh);
  return n;
}

bool JobQueue::retry(std::int64_t job_id, bool fresh) {
  std::lock_guard lock(m_mutex);
  Transaction tx(m_db);
  m_db.prepare("UPDATE jobs SET state = 'queued', error = NULL, cancel_requested = 0, finished_at = NULL, "
               "fresh_requested = ?2 WHERE id = ?1 AND state IN ('failed', 'lost', 'cancelled')")
      .bind(1, job_id).bind(2, fresh ? 1 : 0).run();
  const bool changed = m_db.changes() > 0;
  tx.commit();
  if (changed) publishState(job_id, "queued");
  return changed;
}

}  // namespace poreflow::queue
