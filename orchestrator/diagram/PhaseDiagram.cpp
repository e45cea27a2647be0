#include "orchestrator/diagram/PhaseDiagram.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <tuple>
#include <variant>

#include "engine/experiment/JobSpec.hpp"
#include "engine/stats/FroudeFit.hpp"

namespace poreflow::diagram {

using json = nlohmann::json;
using namespace poreflow::engine::experiment;

namespace {
/// Axis values are canonical (12 significant digits), so a relative 1e-9 tells them apart.
constexpr double kSame = 1e-9;

json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

/// The WHERE of a query over jobs j, with its parameters in the order of their ?s.
struct JobWhere {
  std::string sql = " WHERE 1";
  std::vector<std::variant<double, std::int64_t, std::string>> params;

  /// A fixed axis as a range the axis's index can serve: value +- 1e-9 max(1, |value|).
  void axis(const std::string& column, double value) {
    const double tolerance = kSame * std::max(1.0, std::abs(value));
    sql += " AND j." + column + " BETWEEN ? AND ?";
    params.insert(params.end(), {value - tolerance, value + tolerance});
  }
  void sweep(const std::optional<std::int64_t>& id) {
    if (!id) return;
    sql += " AND j.id IN (SELECT job_id FROM sweep_jobs WHERE sweep_id = ?)";
    params.emplace_back(*id);
  }
  void setup(const std::string& hash) {
    sql += " AND j.study_setup_hash = ?";
    params.emplace_back(hash);
  }
  void bind(store::Statement& stmt) const {
    for (std::size_t k = 0; k < params.size(); ++k)
      std::visit([&](const auto& v) { stmt.bind(static_cast<int>(k + 1), v); }, params[k]);
  }
};

/// A setup as the answer shows it: how it differs from the paper's protocol, field by field.
json describeSetup(const std::string& hash, std::int64_t jobs, const json& setup) {
  const json& paper = paperStudySetup();
  json differences = json::array();
  for (const std::string& field : specDifferences(setup, paper)) {
    std::string pointer = "/" + field;
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    const json::json_pointer at(pointer);
    differences.push_back({{"field", field},
                           {"value", setup.contains(at) ? setup[at] : json(nullptr)},
                           {"paper", paper.contains(at) ? paper[at] : json(nullptr)}});
  }
  return {{"hash", hash}, {"paper", differences.empty()}, {"jobs", jobs}, {"differences", differences}};
}

/// The setups of the jobs `where` selects (the paper's protocol first, then by jobs), and the
/// one to pool: `requested` (even when it has none of them), else the first.
std::pair<json, json> chooseSetup(store::Database& db, const std::string& from, const JobWhere& where,
                                  const std::optional<std::string>& requested) {
  auto stmt =
      db.prepare("SELECT j.study_setup_hash, COUNT(*), s.setup FROM " + from +
                 " JOIN study_setups s ON s.hash = j.study_setup_hash" + where.sql + " GROUP BY j.study_setup_hash");
  where.bind(stmt);
  std::vector<json> setups;
  while (stmt.step()) setups.push_back(describeSetup(stmt.getText(0), stmt.getInt(1), json::parse(stmt.getText(2))));
  std::sort(setups.begin(), setups.end(), [](const json& a, const json& b) {
    return std::tuple(!a["paper"].get<bool>(), -a["jobs"].get<std::int64_t>(), a["hash"].get<std::string>()) <
           std::tuple(!b["paper"].get<bool>(), -b["jobs"].get<std::int64_t>(), b["hash"].get<std::string>());
  });
  json chosen = setups.empty() ? json(nullptr) : setups.front();
  if (requested) {
    const auto it = std::find_if(setups.begin(), setups.end(), [&](const json& s) { return s["hash"] == *requested; });
    chosen = it != setups.end() ? *it : json{{"hash", *requested}, {"jobs", 0}};
  }
  return {chosen, setups};
}

}  // namespace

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
  std::string key =
      q.x + "|" + q.y + "|" + (q.sweep_id ? std::to_string(*q.sweep_id) : "") + "|" + q.setup.value_or("");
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
  JobWhere where;
  for (const auto& [axis, value] : q.fixed) where.axis(axis, value);
  where.sweep(q.sweep_id);
  const auto [setup, setups] = chooseSetup(db, "jobs j", where, q.setup);
  if (setup.is_null())
    return {{"x", q.x},         {"y", q.y},         {"fixed", q.fixed},
            {"setup", nullptr}, {"setups", setups}, {"cells", json::array()}};
  const std::string setup_hash = setup["hash"];
  where.setup(setup_hash);
  auto stmt = db.prepare("SELECT j.id, j." + q.x + ", j." + q.y +
                         ", j.state, r.result_path, r.Fr_m FROM jobs j "
                         "LEFT JOIN results r ON r.job_id = j.id" +
                         where.sql + " ORDER BY j." + q.x + ", j." + q.y + ", j.id");
  where.bind(stmt);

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
    json cell = {{q.x, c.x},
                 {q.y, c.y},
                 {"jobs", c.all.size()},
                 {"replicas", c.done.size()},
                 {"pending", c.all.size() - c.done.size() - static_cast<std::size_t>(c.failed)},
                 {"failed", c.failed},
                 {"job_ids", c.all},
                 {"setup", setup_hash}};
    double fr = 0;
    for (double f : c.Fr_m) fr += f / static_cast<double>(c.Fr_m.size());
    cell["Fr_m"] = c.Fr_m.empty() ? json(nullptr) : json(fr);
    if (c.done.empty()) {
      cell.update({{"state", c.failed == static_cast<int>(c.all.size()) ? "failed" : "pending"},
                   {"alpha", nullptr},
                   {"alpha_ci", nullptr},
                   {"p_alpha_gt_1", nullptr},
                   {"state_certain", false},
                   {"n_clogs", 0},
                   {"mean_avalanche_size", nullptr}});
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
  return {{"x", q.x}, {"y", q.y}, {"fixed", q.fixed}, {"setup", setup}, {"setups", setups}, {"cells", out_cells}};
}

json PhaseDiagram::froude(store::Database& db, const FroudeQuery& q) {
  JobWhere where;
  where.sql += " AND r.state = 'continuous' AND r.Fr_m IS NOT NULL";
  if (q.mu_s) where.axis("mu_s", *q.mu_s);
  if (q.e) where.axis("e", *q.e);
  if (q.Lx_mm) where.axis("Lx_mm", *q.Lx_mm);
  where.sweep(q.sweep_id);
  const char* from = "jobs j JOIN results r ON r.job_id = j.id";
  const auto [setup, setups] = chooseSetup(db, from, where, q.setup);
  where.setup(setup.is_null() ? std::string() : setup["hash"].get<std::string>());
  auto stmt = db.prepare(std::string("SELECT j.id, j.D_over_dp, j.mu_s, j.e, j.Lx_mm, r.Fr_m FROM ") + from +
                         where.sql + " ORDER BY j.mu_s, j.D_over_dp, j.id");
  where.bind(stmt);
  json points = json::array();
  std::vector<FroudePoint> fit_points;
  while (stmt.step()) {
    points.push_back({{"job_id", stmt.getInt(0)},
                      {"D_over_dp", stmt.getDouble(1)},
                      {"mu_s", stmt.getDouble(2)},
                      {"e", stmt.getDouble(3)},
                      {"Lx_mm", stmt.getDouble(4)},
                      {"Fr_m", stmt.getDouble(5)}});
    fit_points.push_back({stmt.getDouble(1), stmt.getDouble(2), stmt.getDouble(5)});
  }
  json fit = nullptr;
  if (const auto f = fitFroude(fit_points))
    fit = {{"points", f->points},
           {"Theta", f->Theta},
           {"Theta_se", opt(f->Theta_se)},
           {"chi", opt(f->chi)},
           {"chi_se", opt(f->chi_se)},
           {"xi", opt(f->xi)},
           {"xi_se", opt(f->xi_se)},
           {"offset", f->chi ? json(nullptr) : json(f->offset)},
           {"offset_se", opt(f->offset_se)},
           {"rms_residual", f->rms_residual}};
  return {{"points", points},
          {"fit", fit},
          {"equation", "Fr_m = Theta (D/dp - chi mu_s - xi)"},
          {"paper", {{"Theta", kPaperTheta}, {"chi", kPaperChi}, {"xi", kPaperXi}}},
          {"setup", setup},
          {"setups", setups}};
}

}  // namespace poreflow::diagram
