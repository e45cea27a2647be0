#include "orchestrator/diagram/PhaseDiagram.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "engine/stats/FroudeFit.hpp"

namespace poreflow::diagram {

using json = nlohmann::json;
using namespace poreflow::engine::experiment;

namespace {
constexpr const char* kAxes[] = {"D_over_dp", "mu_s", "e", "Lx_mm"};
/// Axis values are canonical (12 significant digits), so a relative 1e-9 tells them apart.
constexpr double kSame = 1e-9;

json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

/// A fixed axis as a range the axis's index can serve: value +- 1e-9 max(1, |value|).
std::string axisFilter(const std::string& column, int param) {
  return " AND j." + column + " BETWEEN ?" + std::to_string(param) + " AND ?" + std::to_string(param + 1);
}

void bindAxis(store::Statement& stmt, int param, double value) {
  const double tolerance = kSame * std::max(1.0, std::abs(value));
  stmt.bind(param, value - tolerance).bind(param + 1, value + tolerance);
}

/// Which jobs a query pools: a sweep's, when one is named (?param binds its id); else the jobs
/// under the paper's law, so that a sweep of model switches (a job spec with `model`) never
/// mixes into the study's diagram.
std::string jobSetFilter(const std::optional<std::int64_t>& sweep_id, int param) {
  if (sweep_id) return " AND j.id IN (SELECT job_id FROM sweep_jobs WHERE sweep_id = ?" + std::to_string(param) + ")";
  // The study's answers are the paper's law and protocol: the porous frame (not a single
  // orifice), no model switch, the bed re-inserted.
  return " AND json_extract(j.spec, '$.model') IS NULL AND json_extract(j.spec, '$.reinsert') IS NULL"
         " AND COALESCE(json_extract(j.spec, '$.geometry'), 'frame') = 'frame'";
}

}  // namespace

bool isAxis(const std::string& name) { return std::find(std::begin(kAxes), std::end(kAxes), name) != std::end(kAxes); }

std::optional<double> axisDefault(const std::string& axis) {
  if (axis == "mu_s") return 0.3;
  if (axis == "e") return 0.6;
  if (axis == "Lx_mm") return 6.0;
  return std::nullopt;
}

ReplicaClogs PhaseDiagram::replicaClogs(std::int64_t job_id, const std::string& result_path) {
  if (const auto it = m_replicas.find(job_id); it != m_replicas.end()) return it->second;
  std::ifstream in(m_data_dir / result_path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read the result of job " + std::to_string(job_id));
  const json c = json::parse(in).at("clogs");
  ReplicaClogs r;
  r.clog_durations_s = c.at("clog_durations_s").get<std::vector<double>>();
  if (c.at("censored_clog_s").is_number()) r.censored_clog_s = c["censored_clog_s"].get<double>();
  r.arrested = c.at("arrested").get<bool>();
  r.avalanche_sizes = c.at("avalanche_sizes").get<std::vector<std::size_t>>();
  return m_replicas[job_id] = std::move(r);
}

PooledClogs PhaseDiagram::pooled(const std::vector<std::int64_t>& ids, const std::vector<std::string>& paths) {
  std::lock_guard lock(m_mutex);
  if (const auto it = m_cells.find(ids); it != m_cells.end()) return it->second;
  std::vector<ReplicaClogs> reps;
  for (std::size_t k = 0; k < ids.size(); ++k) reps.push_back(replicaClogs(ids[k], paths[k]));
  return m_cells[ids] = poolReplicas(reps);
}

std::string PhaseDiagram::diagram(store::Database& db, const DiagramQuery& q, std::uint64_t version) {
  std::string key = q.x + "|" + q.y + "|" + (q.sweep_id ? std::to_string(*q.sweep_id) : "");
  for (const auto& [axis, value] : q.fixed) key += "|" + axis + "=" + json(value).dump();
  // One assembly at a time: when the store moves, the requests that arrive meanwhile wait for
  // that one answer instead of each building their own on the same cores.
  std::lock_guard lock(m_answers_mutex);
  if (const auto it = m_answers.find(key); it != m_answers.end() && it->second.first == version)
    return it->second.second;
  std::string answer = assemble(db, q).dump();
  if (m_answers.size() >= 64) m_answers.clear();  // a bound; the common queries come back at once
  m_answers[key] = {version, answer};
  return answer;
}

json PhaseDiagram::assemble(store::Database& db, const DiagramQuery& q) {
  std::string sql = "SELECT j.id, j." + q.x + ", j." + q.y + ", j.state, r.result_path, r.Fr_m FROM jobs j "
                    "LEFT JOIN results r ON r.job_id = j.id WHERE 1";
  int param = 1;
  for (const auto& [axis, value] : q.fixed) {
    sql += axisFilter(axis, param);
    param += 2;
  }
  sql += jobSetFilter(q.sweep_id, param);
  sql += " ORDER BY j." + q.x + ", j." + q.y + ", j.id";
  auto stmt = db.prepare(sql);
  param = 1;
  for (const auto& [axis, value] : q.fixed) {
    bindAxis(stmt, param, value);
    param += 2;
  }
  if (q.sweep_id) stmt.bind(param, *q.sweep_id);

  struct Cell {
    double x, y;
    std::vector<std::int64_t> all, done;
    std::vector<std::string> paths;
    std::vector<double> Fr_m;
    int failed = 0;
  };
  std::vector<Cell> cells;
  while (stmt.step()) {
    const double x = stmt.getDouble(1), y = stmt.getDouble(2);
    if (cells.empty() || std::abs(cells.back().x - x) > kSame * std::max(1.0, std::abs(x)) ||
        std::abs(cells.back().y - y) > kSame * std::max(1.0, std::abs(y)))
      cells.push_back({x, y, {}, {}, {}, {}, 0});
    Cell& c = cells.back();
    c.all.push_back(stmt.getInt(0));
    const std::string state = stmt.getText(3);
    c.failed += state == "failed" || state == "cancelled";
    if (state == "done" && !stmt.isNull(4)) {
      c.done.push_back(stmt.getInt(0));
      c.paths.push_back(stmt.getText(4));
      if (!stmt.isNull(5)) c.Fr_m.push_back(stmt.getDouble(5));
    }
  }
  json out_cells = json::array();
  for (const Cell& c : cells) {
    json cell = {{q.x, c.x}, {q.y, c.y}, {"jobs", c.all.size()}, {"replicas", c.done.size()},
                 {"pending", c.all.size() - c.done.size() - static_cast<std::size_t>(c.failed)},
                 {"failed", c.failed}, {"job_ids", c.all}};
    double fr = 0;
    for (double f : c.Fr_m) fr += f / static_cast<double>(c.Fr_m.size());
    cell["Fr_m"] = c.Fr_m.empty() ? json(nullptr) : json(fr);
    if (c.done.empty()) {
      cell.update({{"state", c.failed == static_cast<int>(c.all.size()) ? "failed" : "pending"},
                   {"alpha", nullptr}, {"alpha_ci", nullptr}, {"p_alpha_gt_1", nullptr}, {"state_certain", false},
                   {"n_clogs", 0}, {"mean_avalanche_size", nullptr}});
    } else {
      const PooledClogs p = pooled(c.done, c.paths);
      cell.update({{"state", toString(p.state)},
                   {"alpha", p.tail.fit ? json(p.tail.fit->alpha) : json(nullptr)},
                   {"alpha_ci", p.tail.alpha_ci ? json(*p.tail.alpha_ci) : json(nullptr)},
                   {"p_alpha_gt_1", opt(p.tail.p_alpha_gt_1)},
                   {"state_certain", p.state_certain},
                   {"n_clogs", p.n_clogs},
                   {"mean_avalanche_size", opt(p.mean_avalanche_size)}});
    }
    out_cells.push_back(std::move(cell));
  }
  json fixed = json::object();
  for (const auto& [axis, value] : q.fixed) fixed[axis] = value;
  return {{"x", q.x}, {"y", q.y}, {"fixed", fixed}, {"cells", out_cells}};
}

json PhaseDiagram::froude(store::Database& db, const FroudeQuery& q) {
  std::string sql = "SELECT j.id, j.D_over_dp, j.mu_s, j.e, j.Lx_mm, r.Fr_m FROM jobs j JOIN results r ON r.job_id = j.id "
                    "WHERE r.state = 'continuous' AND r.Fr_m IS NOT NULL";
  std::vector<std::pair<std::string, double>> filters;
  if (q.mu_s) filters.emplace_back("mu_s", *q.mu_s);
  if (q.e) filters.emplace_back("e", *q.e);
  if (q.Lx_mm) filters.emplace_back("Lx_mm", *q.Lx_mm);
  int param = 1;
  for (const auto& [axis, value] : filters) {
    sql += axisFilter(axis, param);
    param += 2;
  }
  sql += jobSetFilter(q.sweep_id, param);
  sql += " ORDER BY j.mu_s, j.D_over_dp, j.id";
  auto stmt = db.prepare(sql);
  param = 1;
  for (const auto& [axis, value] : filters) {
    bindAxis(stmt, param, value);
    param += 2;
  }
  if (q.sweep_id) stmt.bind(param, *q.sweep_id);
  json points = json::array();
  std::vector<FroudePoint> fit_points;
  while (stmt.step()) {
    points.push_back({{"job_id", stmt.getInt(0)}, {"D_over_dp", stmt.getDouble(1)}, {"mu_s", stmt.getDouble(2)},
                      {"e", stmt.getDouble(3)}, {"Lx_mm", stmt.getDouble(4)}, {"Fr_m", stmt.getDouble(5)}});
    fit_points.push_back({stmt.getDouble(1), stmt.getDouble(2), stmt.getDouble(5)});
  }
  json fit = nullptr;
  if (const auto f = fitFroude(fit_points))
    fit = {{"points", f->points},     {"Theta", f->Theta},         {"Theta_se", opt(f->Theta_se)},
           {"chi", opt(f->chi)},      {"chi_se", opt(f->chi_se)},  {"xi", opt(f->xi)},
           {"xi_se", opt(f->xi_se)},  {"offset", f->chi ? json(nullptr) : json(f->offset)},
           {"offset_se", opt(f->offset_se)}, {"rms_residual", f->rms_residual}};
  return {{"points", points},
          {"fit", fit},
          {"equation", "Fr_m = Theta (D/dp - chi mu_s - xi)"},
          {"paper", {{"Theta", kPaperTheta}, {"chi", kPaperChi}, {"xi", kPaperXi}}}};
}

}  // namespace poreflow::diagram
