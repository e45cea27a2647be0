#include "orchestrator/api/StudyReader.hpp"

#include <algorithm>

#include "orchestrator/queue/JobQueue.hpp"

namespace poreflow::api {

using json = nlohmann::json;
using store::Statement;

namespace {
json optional(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json optionalJson(const std::optional<std::string>& text) { return text ? json::parse(*text) : json(nullptr); }
}  // namespace

json StudyReader::sweepSummary(std::int64_t id, const std::string& name, int priority, double created_at) {
  json counts = json::object();
  for (const char* s : queue::kJobStates) counts[s] = 0;
  // Done: the plans of the finished jobs and, of a running one, the particle-steps its progress
  // counts so far (at most its plan), so that a sweep of hours-long jobs shows progress and an
  // ETA before its first job ends.
  Statement q = m_db.prepare(
      "SELECT j.state, COUNT(*), SUM(j.planned_particle_steps), "
      "SUM(CASE WHEN j.state = 'done' THEN j.planned_particle_steps "
      "WHEN j.state = 'running' AND json_valid(j.progress) THEN "
      "MIN(j.planned_particle_steps, MAX(0, COALESCE(json_extract(j.progress, '$.particle_steps'), 0))) "
      "ELSE 0 END) "
      "FROM sweep_jobs s JOIN jobs j ON j.id = s.job_id WHERE s.sweep_id = ? GROUP BY j.state");
  q.bind(1, id);
  std::int64_t total = 0;
  double planned = 0, done_steps = 0;
  while (q.step()) {
    counts[q.getText(0)] = q.getInt(1);
    total += q.getInt(1);
    planned += q.getDouble(2);
    done_steps += q.getDouble(3);
  }
  // Throughput: those particle-steps over the time since the first job started, to now while a
  // job runs, else to the last job's end; the ETA divides what is left by it.
  Statement span = m_db.prepare(
      "SELECT MIN(a.started_at), MAX(j.finished_at) FROM sweep_jobs s JOIN jobs j ON j.id = s.job_id "
      "JOIN attempts a ON a.job_id = j.id WHERE s.sweep_id = ?");
  span.bind(1, id);
  json throughput = nullptr, eta = nullptr;
  const bool running = counts["running"].get<std::int64_t>() > 0;
  if (span.step() && !span.isNull(0) && (running || !span.isNull(1)) && done_steps > 0) {
    const double wall = (running ? queue::systemSeconds() : span.getDouble(1)) - span.getDouble(0);
    if (wall > 0) {
      throughput = done_steps / wall;
      eta = (planned - done_steps) / (done_steps / wall);
    }
  }
  span.run();
  const std::int64_t finished = counts["done"].get<std::int64_t>() + counts["failed"].get<std::int64_t>() +
                                counts["cancelled"].get<std::int64_t>();
  return {{"id", id},
          {"name", name},
          {"priority", priority},
          {"created_at", created_at},
          {"jobs", total},
          {"counts", counts},
          {"finished", finished},
          {"planned_particle_steps", planned},
          {"done_particle_steps", done_steps},
          {"particle_steps_per_s", throughput},
          {"eta_s", eta}};
}

json StudyReader::sweeps(std::int64_t limit, std::int64_t offset, const std::string& name) {
  // instr() rather than LIKE: a name's % and _ are the user's characters, not patterns.
  const char* where = " WHERE ?1 = '' OR instr(name, ?1) > 0";
  Statement total = m_db.prepare(std::string("SELECT COUNT(*) FROM sweeps") + where);
  total.bind(1, name);
  total.step();
  const std::int64_t n = total.getInt(0);
  total.run();
  Statement q = m_db.prepare(std::string("SELECT id, name, priority, created_at FROM sweeps") + where +
                             " ORDER BY id LIMIT ?2 OFFSET ?3");
  q.bind(1, name).bind(2, limit).bind(3, offset);
  std::vector<std::tuple<std::int64_t, std::string, int, double>> rows;
  while (q.step()) rows.emplace_back(q.getInt(0), q.getText(1), static_cast<int>(q.getInt(2)), q.getDouble(3));
  json out = json::array();
  for (const auto& [id, sweep_name, priority, created] : rows)
    out.push_back(sweepSummary(id, sweep_name, priority, created));
  return {{"sweeps", out}, {"total", n}, {"limit", limit}, {"offset", offset}};
}

std::optional<json> StudyReader::sweep(std::int64_t id) {
  Statement q = m_db.prepare("SELECT name, priority, created_at, request FROM sweeps WHERE id = ?");
  q.bind(1, id);
  if (!q.step()) return std::nullopt;
  const std::string name = q.getText(0), request = q.getText(3);
  const int priority = static_cast<int>(q.getInt(1));
  const double created = q.getDouble(2);
  q.run();
  json s = sweepSummary(id, name, priority, created);
  s["request"] = json::parse(request);
  return s;
}

namespace {
constexpr const char* kJobColumns =
    "j.id, j.spec_hash, j.D_over_dp, j.mu_s, j.e, j.Lx_mm, j.packing_seed, j.state, j.priority, j.progress, "
    "j.sim_time_s, j.error, j.planned_particle_steps, r.state, r.alpha, r.n_clogs, r.Fr_m, j.checkpoint_hash, "
    "j.study_setup_hash";

json jobRow(const Statement& q) {
  json j = {{"id", q.getInt(0)},
            {"spec_hash", q.getText(1)},
            {"D_over_dp", q.getDouble(2)},
            {"mu_s", q.getDouble(3)},
            {"e", q.getDouble(4)},
            {"Lx_mm", q.getDouble(5)},
            {"packing_seed", q.getInt(6)},
            {"state", q.getText(7)},
            {"priority", q.getInt(8)},
            {"progress", optionalJson(q.optText(9))},
            {"checkpoint_sim_time_s", optional(q.optDouble(10))},
            {"error", q.isNull(11) ? json(nullptr) : json(q.getText(11))},
            {"planned_particle_steps", q.getDouble(12)},
            {"checkpoint_hash", q.isNull(17) ? json(nullptr) : json(q.getText(17))},
            {"setup", q.isNull(18) ? json(nullptr) : json(q.getText(18))}};
  j["result"] = q.isNull(13) ? json(nullptr)
                             : json{{"state", q.getText(13)},
                                    {"alpha", optional(q.optDouble(14))},
                                    {"n_clogs", q.getInt(15)},
                                    {"Fr_m", optional(q.optDouble(16))}};
  return j;
}
}  // namespace

namespace {
/// The WHERE of a job filter, its parameters numbered from ?1 in bindFilter's order; returns the
/// next free number (where a query's own parameters start).
int filterSql(const JobFilter& f, std::string& sql) {
  sql += " WHERE 1";
  int param = 1;
  if (f.sweep_id)
    sql += " AND j.id IN (SELECT job_id FROM sweep_jobs WHERE sweep_id = ?" + std::to_string(param++) + ")";
  if (f.state) sql += " AND j.state = ?" + std::to_string(param++);
  if (f.setup) sql += " AND j.study_setup_hash = ?" + std::to_string(param++);
  for (const auto& [axis, range] : f.ranges) {  // axis names are checked by the route: columns
    sql += " AND j." + axis + " BETWEEN ?" + std::to_string(param) + " AND ?" + std::to_string(param + 1);
    param += 2;
  }
  return param;
}

void bindFilter(Statement& q, const JobFilter& f) {
  int param = 1;
  if (f.sweep_id) q.bind(param++, *f.sweep_id);
  if (f.state) q.bind(param++, *f.state);
  if (f.setup) q.bind(param++, *f.setup);
  for (const auto& [axis, range] : f.ranges) {
    q.bind(param, range.first).bind(param + 1, range.second);
    param += 2;
  }
}
}  // namespace

json StudyReader::jobs(const JobFilter& f) {
  std::string where;
  const int page = filterSql(f, where);
  Statement total = m_db.prepare("SELECT COUNT(*) FROM jobs j" + where);
  bindFilter(total, f);
  total.step();
  const std::int64_t n = total.getInt(0);
  total.run();
  Statement q =
      m_db.prepare(std::string("SELECT ") + kJobColumns + " FROM jobs j LEFT JOIN results r ON r.job_id = j.id" +
                   where + " ORDER BY j.id LIMIT ?" + std::to_string(page) + " OFFSET ?" + std::to_string(page + 1));
  bindFilter(q, f);
  q.bind(page, f.limit).bind(page + 1, f.offset);
  json items = json::array();
  while (q.step()) items.push_back(jobRow(q));
  return {{"jobs", items}, {"total", n}, {"limit", f.limit}, {"offset", f.offset}};
}

std::optional<json> StudyReader::job(std::int64_t id) {
  Statement q = m_db.prepare(std::string("SELECT ") + kJobColumns +
                             ", j.spec FROM jobs j LEFT JOIN results r ON r.job_id = j.id WHERE j.id = ?");
  q.bind(1, id);
  if (!q.step()) return std::nullopt;
  json j = jobRow(q);
  j["spec"] = json::parse(q.getText(19));
  q.run();
  json attempts = json::array();
  Statement a = m_db.prepare(
      "SELECT id, worker, started_at, ended_at, outcome, sim_time_s, error FROM attempts WHERE job_id = ? ORDER BY id");
  a.bind(1, id);
  while (a.step())
    attempts.push_back({{"id", a.getInt(0)},
                        {"worker", a.getText(1)},
                        {"started_at", a.getDouble(2)},
                        {"ended_at", optional(a.optDouble(3))},
                        {"outcome", a.isNull(4) ? json(nullptr) : json(a.getText(4))},
                        {"sim_time_s", optional(a.optDouble(5))},
                        {"error", a.isNull(6) ? json(nullptr) : json(a.getText(6))}});
  j["attempts"] = attempts;
  json sweeps = json::array();
  Statement s = m_db.prepare("SELECT sweep_id FROM sweep_jobs WHERE job_id = ? ORDER BY sweep_id");
  s.bind(1, id);
  while (s.step()) sweeps.push_back(s.getInt(0));
  j["sweeps"] = sweeps;
  return j;
}

std::optional<std::string> StudyReader::resultFile(std::int64_t job_id, bool series) {
  Statement q = m_db.prepare(series ? "SELECT series_path FROM results WHERE job_id = ?"
                                    : "SELECT result_path FROM results WHERE job_id = ?");
  q.bind(1, job_id);
  if (!q.step()) return std::nullopt;
  std::string path = q.getText(0);
  q.run();
  return path;
}

std::optional<double> StudyReader::jobParticleStepsPerSecond() {
  Statement q = m_db.prepare(
      "SELECT SUM(planned_particle_steps), (SELECT SUM(a.ended_at - a.started_at) FROM attempts a "
      "JOIN jobs d ON d.id = a.job_id WHERE d.state = 'done' AND a.ended_at IS NOT NULL) "
      "FROM jobs WHERE state = 'done'");
  q.step();
  std::optional<double> speed;
  if (!q.isNull(0) && !q.isNull(1) && q.getDouble(1) > 0) speed = q.getDouble(0) / q.getDouble(1);
  q.run();
  return speed;
}

StudyReader::RunningSpeed StudyReader::runningSpeed() {
  Statement q = m_db.prepare(
      "SELECT COALESCE(SUM(v), 0), COUNT(v) FROM (SELECT json_extract(progress, '$.particle_steps_per_s') AS v "
      "FROM jobs WHERE state = 'running') WHERE v > 0");
  q.step();
  const RunningSpeed out{q.getDouble(0), static_cast<int>(q.getInt(1))};
  q.run();
  return out;
}

json StudyReader::stateCounts() {
  json counts = json::object();
  for (const char* s : queue::kJobStates) counts[s] = 0;
  Statement q = m_db.prepare("SELECT state, COUNT(*) FROM jobs GROUP BY state");
  while (q.step()) counts[q.getText(0)] = q.getInt(1);
  return counts;
}

}  // namespace poreflow::api
