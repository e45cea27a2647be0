#include "orchestrator/api/Routes.hpp"

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <set>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/JobSpec.hpp"
#include "engine/io/JsonInput.hpp"
#include "engine/stats/ClogStatistics.hpp"
#include "orchestrator/api/EngineSpeed.hpp"
#include "orchestrator/api/HttpServer.hpp"
#include "orchestrator/api/Metrics.hpp"
#include "orchestrator/api/RequestHead.hpp"
#include "orchestrator/api/StudyReader.hpp"
#include "orchestrator/api/SweepRequest.hpp"
#include "orchestrator/diagram/PhaseDiagram.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/workers/WorkerPool.hpp"

namespace poreflow::api {

using json = nlohmann::json;

namespace {

/// Client bytes that are not UTF-8 (a path, a parse error's excerpt) are replaced, never thrown on.
std::string dumpSafe(const json& body) { return body.dump(-1, ' ', false, json::error_handler_t::replace); }

void reply(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(dumpSafe(body), "application/json");
}

void replyError(httplib::Response& res, int status, const std::string& message, const std::string& field = "") {
  reply(res, status, {{"error", message}, {"field", field}});
}

/// This thread's read-only connection to the database (httplib's pool threads live as long as
/// the server).
store::Database& reader(const std::string& path) {
  thread_local std::map<std::string, std::unique_ptr<store::Database>> connections;
  auto& db = connections[path];
  if (!db) db = std::make_unique<store::Database>(path, store::Database::Mode::ReadOnly);
  return *db;
}

std::int64_t pathId(const httplib::Request& req, const char* what) {
  const std::string text = req.matches[1];
  if (text.size() > 18) throw RequestError(404, "id", std::string("no ") + what + " " + text);
  return std::stoll(text);
}

std::int64_t queryInt(const httplib::Request& req, const char* key, std::int64_t fallback, std::int64_t lo,
                      std::int64_t hi) {
  if (!req.has_param(key)) return fallback;
  const std::string text = req.get_param_value(key);
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || v < lo || v > hi)
    throw RequestError(400, key,
                       std::string(key) + ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                           "] (got \"" + text.substr(0, 40) + "\")");
  return v;
}

std::optional<double> queryNumber(const httplib::Request& req, const std::string& key) {
  if (!req.has_param(key)) return std::nullopt;
  const std::string text = req.get_param_value(key);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v))
    throw RequestError(400, key, key + ": must be a finite number (got \"" + text.substr(0, 40) + "\")");
  return v;
}

/// The body as a JSON object ({} when empty): anything else is a 400 that says what it is.
json parseBody(const httplib::Request& req) {
  if (req.body.empty()) return json::object();
  if (!isValidUtf8(req.body)) throw RequestError(400, "", "request body: not valid UTF-8 (JSON text is UTF-8)");
  if (const auto nul = req.body.find('\0'); nul != std::string::npos)
    throw RequestError(
        400, "",
        "request body: a NUL byte at byte " + std::to_string(nul) + " (JSON text is UTF-8; UTF-16 is not accepted)");
  json body;
  try {
    body = engine::parseJsonStrict(req.body, "request body");
  } catch (const engine::InputError& e) {
    throw RequestError(400, "", e.what());
  }
  if (!body.is_object())
    throw RequestError(400, "", std::string("request body: must be a JSON object (got ") + body.type_name() + ")");
  return body;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A retry's body: {} or {"fresh": true|false} (true: ignore the checkpoint).
bool freshOption(const json& body) {
  for (const auto& [key, v] : body.items())
    if (key != "fresh") throw RequestError(400, key, key + ": unknown field (fresh)");
  if (body.contains("fresh") && !body["fresh"].is_boolean())
    throw RequestError(400, "fresh", "fresh: must be true or false");
  return body.value("fresh", false);
}

void onlyParams(const httplib::Request& req, const std::vector<std::string>& allowed) {
  for (const auto& param : req.params)
    if (const std::string& key = param.first; std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw RequestError(400, key, key + ": unknown parameter (" + list + ")");
    }
}

/// `names`, then the study's axes.
std::vector<std::string> withAxes(std::vector<std::string> names) {
  names.insert(names.end(), std::begin(engine::experiment::kStudyAxes), std::end(engine::experiment::kStudyAxes));
  return names;
}

/// "a, b, c or d": a list of names as an error message words it.
template <class Names>
std::string wordList(const Names& names) {
  const std::vector<std::string> v(std::begin(names), std::end(names));
  std::string out;
  for (std::size_t k = 0; k < v.size(); ++k) out += (k == 0 ? "" : k + 1 == v.size() ? " or " : ", ") + v[k];
  return out;
}

/// ?setup=: a study setup's hash, 16 lower-case hex digits.
std::optional<std::string> querySetup(const httplib::Request& req) {
  if (!req.has_param("setup")) return std::nullopt;
  const std::string text = req.get_param_value("setup");
  const auto hex = [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); };
  if (text.size() != 16 || !std::all_of(text.begin(), text.end(), hex))
    throw RequestError(400, "setup",
                       "setup: must be a setup's hash, 16 lower-case hex digits (got \"" + text.substr(0, 40) + "\")");
  return text;
}

using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;

/// Turns a handler's exceptions into JSON errors; checks the token for a mutation.
Handler guarded(const Services& services, bool mutation, Handler handler) {
  return [&services, mutation, handler](const httplib::Request& req, httplib::Response& res) {
    if (mutation && !services.token.empty()) {
      const std::string auth = req.get_header_value("Authorization");
      if (!constantTimeEqual(auth, "Bearer " + services.token))
        return replyError(res, 401, "this request needs the header Authorization: Bearer <token>", "Authorization");
    }
    try {
      handler(req, res);
    } catch (const RequestError& e) {
      replyError(res, e.status(), e.what(), e.field());
    } catch (const store::StoreError& e) {
      replyError(res, 503, std::string("the store could not answer: ") + e.what());
    } catch (const std::exception& e) {  // a handler's fault is one request's 500, never the process's end
      std::fprintf(stderr, "poreflowd: %s %s: %s\n", req.method.c_str(), dumpSafe(req.path).c_str(), e.what());
      replyError(res, 500, std::string("internal error: ") + e.what());
    }
  };
}

/// The routes as registered: OpenAPI paths ({id}) and their patterns, for the metrics' labels,
/// 405 answers and `poreflowd --routes`.
class RouteTable {
 public:
  void add(const std::string& method, const std::string& path, const std::string& pattern) {
    m_routes.push_back({{method, path}, std::regex(pattern)});
  }
  /// The OpenAPI path of the route `path` matches (for any method), or "other".
  std::string label(const std::string& path) const {
    for (const auto& [info, re] : m_routes)
      if (std::regex_match(path, re)) return info.path;
    return "other";
  }
  /// The methods of the routes that match `path`, "GET, POST".
  std::string methodsFor(const std::string& path) const {
    std::string out;
    for (const auto& [info, re] : m_routes)
      if (std::regex_match(path, re) && out.find(info.method) == std::string::npos)
        out += (out.empty() ? "" : ", ") + info.method;
    return out;
  }
  std::vector<RouteInfo> list() const {
    std::vector<RouteInfo> out;
    for (const auto& r : m_routes) out.push_back(r.first);
    return out;
  }

 private:
  std::vector<std::pair<RouteInfo, std::regex>> m_routes;
};

/// Registers a route by its OpenAPI path; {id} matches a decimal id, other {names} `pattern`.
class Router {
 public:
  Router(httplib::Server& server, RouteTable& table) : m_server(server), m_table(table) {}
  void get(const std::string& path, Handler h, const std::string& pattern = "") {
    add("GET", path, std::move(h), pattern);
  }
  void post(const std::string& path, Handler h) { add("POST", path, std::move(h), ""); }
  void del(const std::string& path, Handler h) { add("DELETE", path, std::move(h), ""); }

 private:
  void add(const std::string& method, const std::string& path, Handler h, std::string pattern) {
    const bool derive = pattern.empty();
    for (std::size_t k = 0; derive && k < path.size(); ++k) {
      if (path.compare(k, 4, "{id}") == 0) {
        pattern += R"((\d+))";
        k += 3;
      } else {
        pattern += path[k] == '.' ? std::string("\\.") : std::string(1, path[k]);
      }
    }
    m_table.add(method, path, pattern);
    if (method == "GET") m_server.Get(pattern, std::move(h));
    else if (method == "POST") m_server.Post(pattern, std::move(h));
    else m_server.Delete(pattern, std::move(h));
  }
  httplib::Server& m_server;
  RouteTable& m_table;
};

void sweepRoutes(Router& server, const Services& s) {
  server.post("/api/v1/sweeps", guarded(s, true, [&s](const httplib::Request& req, httplib::Response& res) {
                const SweepRequest sweep = parseSweepRequest(parseBody(req));
                if (sweep.dry_run) {
                  StudyReader study(reader(s.database_path));
                  const auto speed = s.speed ? std::optional(s.speed->estimate(study)) : std::nullopt;
                  const auto jobs = sweep.submission.jobs.size();
                  const double parallel =
                      static_cast<double>(std::max<std::size_t>(1, std::min<std::size_t>(jobs, s.workers)));
                  return reply(res, 200,
                               {{"dry_run", true},
                                {"jobs", jobs},
                                {"planned_particle_steps", sweep.planned_particle_steps},
                                {"workers", s.workers},
                                {"threads_per_job", s.threads_per_job},
                                {"job_particle_steps_per_s", speed ? json(speed->particle_steps_per_s) : json(nullptr)},
                                {"speed_source", speed ? json(speed->source) : json(nullptr)},
                                {"speed_basis", speed ? json(speed->basis) : json(nullptr)},
                                {"estimated_wall_s",
                                 speed ? json(sweep.planned_particle_steps / (speed->particle_steps_per_s * parallel))
                                       : json(nullptr)}});
                }
                const queue::Submitted done = s.queue->submit(sweep.submission);
                if (s.pool) s.pool->notify();
                reply(res, 201,
                      {{"sweep_id", done.sweep_id},
                       {"job_ids", done.job_ids},
                       {"created", done.created},
                       {"attached", done.attached},
                       {"reused", done.reused},
                       {"planned_particle_steps", sweep.planned_particle_steps}});
              }));
  server.get("/api/v1/sweeps", guarded(s, false, [&s](const httplib::Request& req, httplib::Response& res) {
               onlyParams(req, {"limit", "offset", "name"});
               const auto limit = queryInt(req, "limit", 100, 1, 1000);
               const auto offset = queryInt(req, "offset", 0, 0, INT64_MAX);
               const std::string name = req.has_param("name") ? req.get_param_value("name") : "";
               reply(res, 200, StudyReader(reader(s.database_path)).sweeps(limit, offset, name));
             }));
  server.del("/api/v1/sweeps/{id}", guarded(s, true, [&s](const httplib::Request& req, httplib::Response& res) {
               const auto id = pathId(req, "sweep");
               const auto cancelled = s.queue->deleteSweep(id);
               if (!cancelled) throw RequestError(404, "id", "no sweep " + std::to_string(id));
               reply(res, 200, {{"sweep_id", id}, {"deleted", true}, {"cancelled", *cancelled}});
             }));
  server.get("/api/v1/sweeps/{id}", guarded(s, false, [&s](const httplib::Request& req, httplib::Response& res) {
               const auto id = pathId(req, "sweep");
               const auto sweep = StudyReader(reader(s.database_path)).sweep(id);
               if (!sweep) throw RequestError(404, "id", "no sweep " + std::to_string(id));
               reply(res, 200, *sweep);
             }));
  server.post("/api/v1/sweeps/{id}/cancel", guarded(s, true, [&s](const httplib::Request& req, httplib::Response& res) {
                const auto id = pathId(req, "sweep");
                if (!StudyReader(reader(s.database_path)).sweep(id))
                  throw RequestError(404, "id", "no sweep " + std::to_string(id));
                reply(res, 200, {{"sweep_id", id}, {"cancelled", s.queue->cancelSweep(id)}});
              }));
}

void sweepRetryRoute(Router& server, const Services& s) {
  server.post("/api/v1/sweeps/{id}/retry", guarded(s, true, [&s](const httplib::Request& req, httplib::Response& res) {
                const auto id = pathId(req, "sweep");
                const bool fresh = freshOption(parseBody(req));
                if (!StudyReader(reader(s.database_path)).sweep(id))
                  throw RequestError(404, "id", "no sweep " + std::to_string(id));
                const int retried = s.queue->retrySweep(id, fresh);
                if (s.pool && retried > 0) s.pool->notify();
                reply(res, 200, {{"sweep_id", id}, {"retried", retried}});
              }));
}

void jobRoutes(Router& server, const Services& s) {
  server.get("/api/v1/jobs", guarded(s, false, [&s](const httplib::Request& req, httplib::Response& res) {
               JobFilter f;
               if (req.has_param("sweep")) f.sweep_id = queryInt(req, "sweep", 0, 1, INT64_MAX);
               if (req.has_param("state")) {
                 f.state = req.get_param_value("state");
                 if (!queue::isJobState(*f.state))
                   throw RequestError(400, "state", "state: must be " + wordList(queue::kJobStates));
               }
               f.setup = querySetup(req);
               // Axis ranges: D_over_dp_min=2&D_over_dp_max=4 (either end may be left open).
               for (const char* axis : engine::experiment::kStudyAxes) {
                 const auto lo = queryNumber(req, std::string(axis) + "_min");
                 const auto hi = queryNumber(req, std::string(axis) + "_max");
                 if (!lo && !hi) continue;
                 if (lo && hi && *lo > *hi)
                   throw RequestError(400, std::string(axis) + "_min",
                                      std::string(axis) + "_min: must not exceed " + axis + "_max");
                 // The bounds widened by the canonical rounding, so that the ends are inclusive.
                 f.ranges[axis] = {lo ? *lo - 1e-9 * std::max(1.0, std::abs(*lo)) : -1e300,
                                   hi ? *hi + 1e-9 * std::max(1.0, std::abs(*hi)) : 1e300};
               }
               f.limit = queryInt(req, "limit", 100, 1, 1000);
               f.offset = queryInt(req, "offset", 0, 0, INT64_MAX);
               reply(res, 200, StudyReader(reader(s.database_path)).jobs(f));
             }));
  server.get("/api/v1/jobs/{id}", guarded(s, false, [&s](const httplib::Request& req, httplib::Response& res) {
               const auto id = pathId(req, "job");
               const auto job = StudyReader(reader(s.database_path)).job(id);
               if (!job) throw RequestError(404, "id", "no job " + std::to_string(id));
               reply(res, 200, *job);
             }));
  for (const bool series : {false, true}) {
    server.get(series ? "/api/v1/jobs/{id}/series" : "/api/v1/jobs/{id}/result",
               guarded(s, false, [&s, series](const httplib::Request& req, httplib::Response& res) {
                 const auto id = pathId(req, "job");
                 StudyReader r(reader(s.database_path));
                 if (!r.job(id)) throw RequestError(404, "id", "no job " + std::to_string(id));
                 const auto file = r.resultFile(id, series);
                 if (!file) throw RequestError(404, "id", "job " + std::to_string(id) + " has no result yet");
                 res.status = 200;
                 res.set_content(slurp(s.data_dir / *file), "application/json");
               }));
  }
  server.post("/api/v1/jobs/{id}/cancel", guarded(s, true, [&s](const httplib::Request& req, httplib::Response& res) {
                const auto id = pathId(req, "job");
                if (!StudyReader(reader(s.database_path)).job(id))
                  throw RequestError(404, "id", "no job " + std::to_string(id));
                if (!s.queue->cancel(id))
                  throw RequestError(409, "id", "job " + std::to_string(id) + " has already finished");
                reply(res, 200, {{"job_id", id}, {"cancel", "requested"}});
              }));
  server.post("/api/v1/jobs/{id}/retry", guarded(s, true, [&s](const httplib::Request& req, httplib::Response& res) {
                const auto id = pathId(req, "job");
                const bool fresh = freshOption(parseBody(req));
                if (!StudyReader(reader(s.database_path)).job(id))
                  throw RequestError(404, "id", "no job " + std::to_string(id));
                if (!s.queue->retry(id, fresh))
                  throw RequestError(409, "id", "job " + std::to_string(id) + " is not failed, lost or cancelled");
                if (s.pool) s.pool->notify();
                reply(res, 200, {{"job_id", id}, {"state", "queued"}});
              }));
}

void diagramRoutes(Router& server, const Services& s) {
  server.get(
      "/api/v1/phase-diagram", guarded(s, false, [&s](const httplib::Request& req, httplib::Response& res) {
        using engine::experiment::kStudyAxes;
        onlyParams(req, withAxes({"x", "y", "sweep", "setup"}));
        diagram::DiagramQuery q;
        q.x = req.has_param("x") ? req.get_param_value("x") : kStudyAxes[0];
        q.y = req.has_param("y") ? req.get_param_value("y") : kStudyAxes[1];
        for (const auto* axis : {&q.x, &q.y})
          if (!engine::experiment::isStudyAxis(*axis))
            throw RequestError(400, axis == &q.x ? "x" : "y",
                               std::string(axis == &q.x ? "x" : "y") + ": must be " + wordList(kStudyAxes));
        if (q.x == q.y) throw RequestError(400, "y", "y: must differ from x");
        for (const char* axis : kStudyAxes) {
          if (axis == q.x || axis == q.y) {
            if (req.has_param(axis))
              throw RequestError(400, axis, std::string(axis) + ": is an axis of the diagram, not a fixed value");
            continue;
          }
          const auto value = queryNumber(req, axis);
          const auto fallback = engine::experiment::studyAxisDefault(axis);
          if (!value && !fallback)
            throw RequestError(400, axis, std::string(axis) + ": required when it is not an axis of the diagram");
          q.fixed[axis] = value ? *value : *fallback;
        }
        if (req.has_param("sweep")) q.sweep_id = queryInt(req, "sweep", 0, 1, INT64_MAX);
        q.setup = querySetup(req);
        res.status = 200;
        res.set_content(s.diagram->diagram(reader(s.database_path), q, s.queue->stateVersion()), "application/json");
      }));
  server.get("/api/v1/froude", guarded(s, false, [&s](const httplib::Request& req, httplib::Response& res) {
               onlyParams(req, {"mu_s", "e", "Lx_mm", "sweep", "setup"});
               diagram::FroudeQuery q;
               q.mu_s = queryNumber(req, "mu_s");
               q.e = queryNumber(req, "e");
               q.Lx_mm = queryNumber(req, "Lx_mm");
               if (req.has_param("sweep")) q.sweep_id = queryInt(req, "sweep", 0, 1, INT64_MAX);
               q.setup = querySetup(req);
               reply(res, 200, s.diagram->froude(reader(s.database_path), q));
             }));
}

/// GET /events: server-sent events, one "data: {json}" per change, from the one after ?after=N
/// (or from now); a comment every 15 s keeps proxies from closing an idle stream.
void eventRoutes(Router& server, const Services& s) {
  server.get("/api/v1/events", guarded(s, false, [&s](const httplib::Request& req, httplib::Response& res) {
               onlyParams(req, {"after"});
               queue::EventHub& hub = s.queue->events();
               auto start = static_cast<std::uint64_t>(
                   queryInt(req, "after", static_cast<std::int64_t>(hub.last()), 0, INT64_MAX));
               // The numbers restart with each run of the daemon: one beyond this run's last is an
               // earlier run's, and this run's events are all news to that client.
               if (start > hub.last()) start = 0;
               // A stream holds its connection for as long as the client stays: it takes a slot of the
               // streams' own bounded pool, so held streams never take what requests need.
               std::shared_ptr<void> slot;
               if (s.streams && !(slot = s.streams->acquire(req.remote_addr)))
                 throw RequestError(503, "",
                                    "too many event streams open (the limit is per client and in all): close one, or "
                                    "poll GET /api/v1/jobs instead");
               auto seen = std::make_shared<std::uint64_t>(start);
               res.set_header("Cache-Control", "no-cache");
               const std::string boot_id = s.queue->bootId();
               res.set_chunked_content_provider(
                   "text/event-stream", [&hub, seen, slot, boot_id](std::size_t, httplib::DataSink& sink) {
                     const auto events = hub.after(*seen, 15.0);
                     if (hub.closed()) return false;
                     std::string text = events.empty() ? ": keep-alive\n\n" : "";
                     for (json e : events) {
                       *seen = e["seq"].get<std::uint64_t>();
                       e["boot_id"] = boot_id;  // whose numbering the id is
                       text += "id: " + std::to_string(*seen) + "\nevent: " + e["type"].get<std::string>() +
                               "\ndata: " + e.dump() + "\n\n";
                     }
                     return sink.write(text.data(), text.size());
                   });
             }));
}

/// The Prometheus text of the store: jobs by state, the queue depth, the running jobs' speed.
std::string storeMetrics(StudyReader& study) {
  const json counts = study.stateCounts();
  std::string text = "# HELP poreflow_jobs Jobs by state.\n# TYPE poreflow_jobs gauge\n";
  for (const auto& [state, n] : counts.items())
    text += "poreflow_jobs{state=\"" + state + "\"} " + std::to_string(n.get<std::int64_t>()) + "\n";
  const auto waiting = counts["queued"].get<std::int64_t>() + counts["lost"].get<std::int64_t>();
  text += "# HELP poreflow_queue_depth Jobs waiting for a worker (queued or lost).\n";
  text += "# TYPE poreflow_queue_depth gauge\nporeflow_queue_depth " + std::to_string(waiting) + "\n";
  text += "# HELP poreflow_running_particle_steps_per_second The running jobs' engine speed.\n";
  text += "# TYPE poreflow_running_particle_steps_per_second gauge\n";
  text +=
      "poreflow_running_particle_steps_per_second " + std::to_string(study.runningSpeed().particle_steps_per_s) + "\n";
  return text;
}

/// GET /metrics: the store's figures, then the requests' counts and latencies.
void metricsRoute(Router& server, const Services& s) {
  const auto handler = [&s](const httplib::Request&, httplib::Response& res) {
    StudyReader study(reader(s.database_path));
    res.status = 200;
    res.set_content(storeMetrics(study) + (s.metrics ? s.metrics->text() : ""), "text/plain; version=0.0.4");
  };
  server.get("/api/v1/metrics", guarded(s, false, handler));
}

}  // namespace

void closeEventStreams(const Services& s) { s.queue->events().close(); }

void registerRoutes(httplib::Server& http, const Services& s) { registerRoutesWithTable(http, s); }

std::vector<RouteInfo> registerRoutesWithTable(httplib::Server& http, const Services& s) {
  http.set_payload_max_length(kMaxBodyBytes);
  http.set_read_timeout(10, 0);  // a half-sent request gives up its thread (httplib's own listener)
  http.set_tcp_nodelay(true);    // else Nagle and delayed ACKs slow each answer (docs/benchmarks.md)
  auto table = std::make_shared<RouteTable>();
  Router server(http, *table);
  // Healthy only while the store takes a write: a full disk must not read as "ok".
  server.get("/api/v1/healthz", guarded(s, false, [&s](const httplib::Request&, httplib::Response& res) {
               const auto write_error = s.queue->probeWrite();
               reply(res, write_error ? 503 : 200,
                     {{"status", write_error ? "failing" : "ok"},
                      {"error", write_error ? json("the store takes no write: " + *write_error) : json(nullptr)},
                      {"version", engine::experiment::poreflowVersion()},
                      {"boot_id", s.queue->bootId()},
                      {"jobs", StudyReader(reader(s.database_path)).stateCounts()}});
             }));
  // The study's vocabulary, for clients (the page) that would otherwise spell it again.
  server.get("/api/v1/study", guarded(s, false, [](const httplib::Request&, httplib::Response& res) {
               namespace ex = engine::experiment;
               json axes = json::array(), flow_states = json::array();
               for (const char* axis : ex::kStudyAxes) {
                 const auto fallback = ex::studyAxisDefault(axis);
                 axes.push_back({{"name", axis}, {"default", fallback ? json(*fallback) : json(nullptr)}});
               }
               for (const auto state : ex::kFlowStates) flow_states.push_back(ex::toString(state));
               reply(res, 200,
                     {{"axes", axes},
                      {"job_states", queue::kJobStates},
                      {"result_states", flow_states},
                      {"paper_setup", {{"hash", ex::paperStudySetupHash()}, {"setup", ex::paperStudySetup()}}}});
             }));
  server.get("/api/v1/schemas/{name}",
             guarded(s, false,
                     [](const httplib::Request& req, httplib::Response& res) {
                       const std::string which = req.matches[1];
                       res.status = 200;
                       res.set_content(which == "job"     ? engine::experiment::jobSchemaText()
                                       : which == "sweep" ? sweepSchemaText()
                                                          : engine::experiment::resultSchemaText(),
                                       "application/schema+json");
                     }),
             R"(/api/v1/schemas/(job|sweep|result))");
  sweepRoutes(server, s);
  sweepRetryRoute(server, s);
  jobRoutes(server, s);
  diagramRoutes(server, s);
  eventRoutes(server, s);
  metricsRoute(server, s);
  for (const auto& [path, pattern] : registerWebRoutes(http)) table->add("GET", path, pattern);
  if (s.metrics) {
    // The start of each request, kept per server thread, for the latency the logger records.
    static thread_local std::chrono::steady_clock::time_point started;
    http.set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
      started = std::chrono::steady_clock::now();
      return httplib::Server::HandlerResponse::Unhandled;
    });
    // Labelled by the route's pattern, never by the client's path: a path cannot write a line.
    http.set_logger([&s, table](const httplib::Request& req, const httplib::Response& res) {
      s.metrics->record(req.method, table->label(req.path), res.status,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    });
  }
  http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "internal error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    replyError(res, 500, what);
  });
  http.set_error_handler([table](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413)
      return replyError(res, 413, "the request body is larger than " + std::to_string(kMaxBodyBytes) + " bytes");
    if (res.status == 404)
      if (const std::string allow = table->methodsFor(req.path); !allow.empty()) {
        res.set_header("Allow", allow);
        return replyError(res, 405, req.method + " is not a method of " + req.path + " (it has " + allow + ")",
                          "method");
      }
    if (res.status == 404) return replyError(res, 404, "no route " + req.method + " " + req.path);
    replyError(res, res.status, "HTTP " + std::to_string(res.status));
  });
  return table->list();
}

std::vector<RouteInfo> describeRoutes() {
  httplib::Server unused;
  return registerRoutesWithTable(unused, Services{});
}

}  // namespace poreflow::api
