// `poreflow submit | status | diagram | froude | cancel | retry`: the daemon's API for a person
// at a terminal (tables) or a script (--json).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "engine/core/Error.hpp"
#include "engine/io/JsonInput.hpp"
#include "orchestrator/cli/Commands.hpp"
#include "orchestrator/cli/Options.hpp"
#include "orchestrator/client/DaemonClient.hpp"

namespace poreflow::cli {

using json = nlohmann::json;

namespace {

constexpr const char* kCommon =
    "  --url URL     the daemon (default $POREFLOW_URL, else http://127.0.0.1:8080)\n"
    "  --token T     for submit, cancel and retry when the daemon has one (default $POREFLOW_TOKEN)\n"
    "  --json        print the daemon's JSON answer instead of a table\n"
    "Exit status: 0 done; 1 no answer from the daemon, or it failed; 2 bad usage, or the daemon\n"
    "refused the request (its message is printed).\n";

/// The options every daemon command takes, and the rest.
struct Common {
  std::string url, token;
  bool json = false;
  std::vector<std::string> rest;
};

Common parseCommon(const Args& args) {
  Common c;
  c.url = std::getenv("POREFLOW_URL") ? std::getenv("POREFLOW_URL") : "http://127.0.0.1:8080";
  if (const char* t = std::getenv("POREFLOW_TOKEN")) c.token = t;
  for (std::size_t k = 0; k < args.size(); ++k) {
    if (args[k] == "--url") c.url = optionValue(args, k);
    else if (args[k] == "--token") c.token = optionValue(args, k);
    else if (args[k] == "--json") c.json = true;
    else c.rest.push_back(args[k]);
  }
  return c;
}

std::string number(const json& v, const char* format = "%.4g") {
  if (!v.is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v.get<double>());
  return buf;
}

std::string duration(const json& s) {
  if (!s.is_number() || s.get<double>() < 0) return "-";
  const double t = s.get<double>();
  char buf[32];
  if (t < 120) std::snprintf(buf, sizeof buf, "%.0f s", t);
  else if (t < 7200) std::snprintf(buf, sizeof buf, "%.1f min", t / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", t / 3600);
  return buf;
}

std::int64_t idArgument(const std::string& text, const char* what) {
  const long long v = integerOption(what, text);
  if (v < 1) throw engine::InputError(std::string(what) + " must be >= 1");
  return v;
}

/// Runs a command body; maps the failures to the exit status and a message.
int guardedRun(const char* name, const char* usage, const Args& args, const std::function<int(Common&)>& body) {
  if (wantsHelp(args)) {
    std::fputs(usage, stdout);
    std::fputs(kCommon, stdout);
    return 0;
  }
  try {
    Common c = parseCommon(args);
    return body(c);
  } catch (const client::DaemonError& e) {
    std::fprintf(stderr, "poreflow %s: %s\n", name, e.what());
    return e.status() >= 400 && e.status() < 500 ? 2 : 1;
  } catch (const engine::InputError& e) {
    std::fprintf(stderr, "poreflow %s: %s\n", name, e.what());
    return 2;
  }
}

void printSweepTable(const json& sweeps) {
  std::printf("%5s  %-28s %6s %7s %8s %6s %7s %9s %10s  %s\n", "sweep", "name", "jobs", "queued", "running", "done",
              "failed", "cancelled", "p-steps/s", "ETA");
  for (const json& s : sweeps) {
    const json& n = s["counts"];
    std::printf("%5lld  %-28.28s %6lld %7lld %8lld %6lld %7lld %9lld %10s  %s\n", s["id"].get<long long>(),
                s["name"].get<std::string>().c_str(), s["jobs"].get<long long>(),
                n["queued"].get<long long>() + n["lost"].get<long long>(), n["running"].get<long long>(),
                n["done"].get<long long>(), n["failed"].get<long long>(), n["cancelled"].get<long long>(),
                number(s["particle_steps_per_s"], "%.3g").c_str(), duration(s["eta_s"]).c_str());
  }
}

void printJobTable(const json& jobs) {
  std::printf("%6s %6s %5s %5s %6s  %-12s %-9s %15s %7s %6s %9s\n", "job", "D/dp", "mu_s", "e", "Lx_mm", "state",
              "phase", "t_sim/target s", "exits", "clogs", "ETA");
  for (const json& j : jobs) {
    const json& p = j["progress"];
    const json& r = j["result"];
    std::string t = "-", phase = "-", exits = "-", clogs = "-", eta = "-";
    if (p.is_object()) {
      phase = p.value("phase", "-");
      t = p.contains("flow_time_s")
              ? number(p["flow_time_s"], "%.3f") + "/" + number(p.value("target_s", json(nullptr)), "%.3f")
              : number(p["sim_time_s"], "%.3f");
      exits = number(p.value("exits", json(nullptr)), "%.0f");
      clogs = number(p.value("clogs", json(nullptr)), "%.0f");
      if (j["state"] == "running") eta = duration(p.value("eta_s", json(nullptr)));
    }
    std::string state = j["state"];
    if (r.is_object()) state = r["state"].get<std::string>();
    std::printf("%6lld %6s %5s %5s %6s  %-12s %-9s %15s %7s %6s %9s\n", j["id"].get<long long>(),
                number(j["D_over_dp"]).c_str(), number(j["mu_s"]).c_str(), number(j["e"]).c_str(),
                number(j["Lx_mm"]).c_str(), state.c_str(), phase.c_str(), t.c_str(), exits.c_str(), clogs.c_str(),
                eta.c_str());
  }
}

/// "--key value" options as the query string "?key=value&...", refusing other options.
std::string queryFrom(const std::vector<std::string>& options, const std::set<std::string>& keys) {
  std::string query;
  for (std::size_t k = 0; k < options.size(); ++k) {
    const std::string& a = options[k];
    if (!keys.contains(a)) throw engine::InputError("unknown option '" + a + "'");
    query.append(query.empty() ? "?" : "&").append(a, 2, std::string::npos).append("=");
    query.append(optionValue(options, k));
  }
  return query;
}

}  // namespace

int submitCommand(const Args& args) {
  static const char* usage =
      "usage: poreflow submit SWEEP.json [--dry-run] [--url URL] [--token T] [--json]\n"
      "Submits a sweep to the daemon (docs/service.md: name, base job spec, grid of D_over_dp,\n"
      "mu_s, e, Lx_mm lists, replicas, priority); --dry-run prices it (jobs, particle-steps) and\n"
      "stores nothing.\n";
  return guardedRun("submit", usage, args, [](Common& c) {
    std::string file;
    bool dry_run = false;
    for (const auto& a : c.rest) {
      if (a == "--dry-run") dry_run = true;
      else if (!a.empty() && a[0] == '-') throw engine::InputError("unknown option '" + a + "'");
      else if (file.empty()) file = a;
      else throw engine::InputError("unexpected argument '" + a + "'");
    }
    if (file.empty()) throw engine::InputError("no sweep file (poreflow submit --help)");
    json sweep = engine::readJsonFile(file);
    if (dry_run) sweep["dry_run"] = true;
    const json r = client::DaemonClient(c.url, c.token).post("/sweeps", sweep);
    if (c.json) {
      std::cout << r.dump(2) << "\n";
    } else if (dry_run) {
      std::printf("dry run: %lld jobs, %.3g particle-steps; the daemon runs %lld worker(s) x %lld thread(s)\n",
                  r["jobs"].get<long long>(), r["planned_particle_steps"].get<double>(), r["workers"].get<long long>(),
                  r["threads_per_job"].get<long long>());
      if (!r.value("estimated_wall_s", json(nullptr)).is_null())
        std::printf("estimated wall time %s, at %.3g particle-steps/s per job: %s\n",
                    duration(r["estimated_wall_s"]).c_str(), r["job_particle_steps_per_s"].get<double>(),
                    r["speed_basis"].get<std::string>().c_str());
    } else {
      std::printf(
          "sweep %lld: %zu jobs (%lld new, %lld attached to queued or running ones, %lld reused), "
          "%.3g particle-steps\n",
          r["sweep_id"].get<long long>(), r["job_ids"].size(), r["created"].get<long long>(),
          r["attached"].get<long long>(), r["reused"].get<long long>(), r["planned_particle_steps"].get<double>());
    }
    return 0;
  });
}

int statusCommand(const Args& args) {
  static const char* usage =
      "usage: poreflow status [SWEEP] [--url URL] [--json]\n"
      "Without SWEEP: every sweep with its jobs per state, throughput and ETA. With it: the sweep\n"
      "and each of its jobs (state or result, phase, simulated time, exits, clogs, ETA).\n";
  return guardedRun("status", usage, args, [](Common& c) {
    if (c.rest.size() > 1) throw engine::InputError("unexpected argument '" + c.rest[1] + "'");
    client::DaemonClient daemon(c.url, c.token);
    if (c.rest.empty()) {
      const json r = daemon.get("/sweeps");
      if (c.json) std::cout << r.dump(2) << "\n";
      else printSweepTable(r["sweeps"]);
      return 0;
    }
    const std::int64_t id = idArgument(c.rest[0], "SWEEP");
    const json s = daemon.get("/sweeps/" + std::to_string(id));
    json jobs = json::array();
    for (std::int64_t offset = 0;; offset += 1000) {
      const json page =
          daemon.get("/jobs?sweep=" + std::to_string(id) + "&limit=1000&offset=" + std::to_string(offset));
      for (const json& j : page["jobs"]) jobs.push_back(j);
      if (page["jobs"].size() < 1000) break;
    }
    if (c.json) {
      std::cout << json{{"sweep", s}, {"jobs", jobs}}.dump(2) << "\n";
      return 0;
    }
    printSweepTable(json::array({s}));
    std::printf("\n");
    printJobTable(jobs);
    return 0;
  });
}

/// "the paper's protocol", or how a setup differs from it: "Lz_mm 5 (paper 20), ...".
std::string setupText(const json& setup) {
  if (setup.value("paper", false)) return "the paper's protocol";
  std::string text;
  for (const json& d : setup.value("differences", json::array()))
    text += (text.empty() ? "" : ", ") + d["field"].get<std::string>() + " " + d["value"].dump() + " (paper " +
            d["paper"].dump() + ")";
  return text.empty() ? "no job here" : text;
}

/// The setup an answer pooled and the others it could have: the CLI's --setup chooses one.
void printSetups(const json& answer) {
  if (answer["setup"].is_null()) return;
  std::printf("setup %s: %s\n", answer["setup"]["hash"].get<std::string>().c_str(), setupText(answer["setup"]).c_str());
  for (const json& s : answer["setups"])
    if (s["hash"] != answer["setup"]["hash"])
      std::printf("  also here (--setup): %s, %lld jobs: %s\n", s["hash"].get<std::string>().c_str(),
                  s["jobs"].get<long long>(), setupText(s).c_str());
}

int diagramCommand(const Args& args) {
  static const char* usage =
      "usage: poreflow diagram [--x AXIS] [--y AXIS] [--D_over_dp V] [--mu_s V] [--e V] [--Lx_mm V]\n"
      "                        [--sweep N] [--setup HASH] [--url URL] [--json]\n"
      "The phase diagram in the plane of two axes (default D_over_dp and mu_s; the others fixed,\n"
      "by default at the job defaults): C clogged, I intermittent, F continuous (flowing), ?\n"
      "undecided, . pending, x failed; then alpha with its 95% CI and the clogs behind it. One\n"
      "setup is pooled (the paper's protocol where it has jobs): --setup chooses another.\n";
  return guardedRun("diagram", usage, args, [](Common& c) {
    const std::string query =
        queryFrom(c.rest, {"--x", "--y", "--D_over_dp", "--mu_s", "--e", "--Lx_mm", "--sweep", "--setup"});
    const json d = client::DaemonClient(c.url, c.token).get("/phase-diagram" + query);
    if (c.json) {
      std::cout << d.dump(2) << "\n";
      return 0;
    }
    const std::string x = d["x"], y = d["y"];
    std::set<double> xs, ys;
    std::map<std::pair<double, double>, json> at;
    for (const json& cell : d["cells"]) {
      xs.insert(cell[x].get<double>());
      ys.insert(cell[y].get<double>());
      at[{cell[x].get<double>(), cell[y].get<double>()}] = cell;
    }
    static const std::map<std::string, char> mark = {{"clogged", 'C'},   {"intermittent", 'I'}, {"continuous", 'F'},
                                                     {"undecided", '?'}, {"pending", '.'},      {"failed", 'x'}};
    std::printf("phase diagram, %s across, %s down (fixed: %s)\n", x.c_str(), y.c_str(), d["fixed"].dump().c_str());
    printSetups(d);
    std::printf("%10s", "");
    for (double v : xs) std::printf(" %8.4g", v);
    std::printf("\n");
    for (auto yi = ys.rbegin(); yi != ys.rend(); ++yi) {
      std::printf("%10.4g", *yi);
      for (double v : xs) {
        const auto it = at.find({v, *yi});
        std::printf(" %8c", it == at.end() ? ' ' : mark.at(it->second["state"].get<std::string>()));
      }
      std::printf("\n");
    }
    std::printf("\n%8s %8s  %-12s %7s %17s %6s %8s %7s\n", x.c_str(), y.c_str(), "state", "alpha", "95% CI", "clogs",
                "replicas", "Fr_m");
    for (const json& cell : d["cells"]) {
      const std::string ci = cell["alpha_ci"].is_array() ? "[" + number(cell["alpha_ci"][0], "%.2f") + ", " +
                                                               number(cell["alpha_ci"][1], "%.2f") + "]"
                                                         : "-";
      std::printf("%8s %8s  %-12s %7s %17s %6lld %8lld %7s\n", number(cell[x]).c_str(), number(cell[y]).c_str(),
                  cell["state"].get<std::string>().c_str(), number(cell["alpha"], "%.3f").c_str(), ci.c_str(),
                  cell["n_clogs"].get<long long>(), cell["replicas"].get<long long>(),
                  number(cell["Fr_m"], "%.3f").c_str());
    }
    return 0;
  });
}

int froudeCommand(const Args& args) {
  static const char* usage =
      "usage: poreflow froude [--mu_s V] [--e V] [--Lx_mm V] [--sweep N] [--setup HASH] [--url URL] [--json]\n"
      "Fr_m against D/dp over the continuous-flow results, and the least-squares fit of the\n"
      "paper's Eq. 2, Fr_m = Theta (D/dp - chi mu_s - xi), beside the paper's constants.\n";
  return guardedRun("froude", usage, args, [](Common& c) {
    const std::string query = queryFrom(c.rest, {"--mu_s", "--e", "--Lx_mm", "--sweep", "--setup"});
    const json f = client::DaemonClient(c.url, c.token).get("/froude" + query);
    if (c.json) {
      std::cout << f.dump(2) << "\n";
      return 0;
    }
    printSetups(f);
    std::printf("%6s %6s %5s %6s %8s\n", "job", "D/dp", "mu_s", "e", "Fr_m");
    for (const json& p : f["points"])
      std::printf("%6lld %6s %5s %6s %8s\n", p["job_id"].get<long long>(), number(p["D_over_dp"]).c_str(),
                  number(p["mu_s"]).c_str(), number(p["e"]).c_str(), number(p["Fr_m"], "%.4f").c_str());
    const json& fit = f["fit"];
    if (fit.is_null()) {
      std::printf("no fit: it needs continuous results at two or more D/dp\n");
    } else {
      std::printf("Eq. 2 fit over %lld points: Theta %s +- %s, chi %s +- %s, xi %s +- %s (rms residual %s)\n",
                  fit["points"].get<long long>(), number(fit["Theta"]).c_str(), number(fit["Theta_se"]).c_str(),
                  number(fit["chi"]).c_str(), number(fit["chi_se"]).c_str(), number(fit["xi"]).c_str(),
                  number(fit["xi_se"]).c_str(), number(fit["rms_residual"]).c_str());
      if (fit["chi"].is_null())
        std::printf("one mu_s only: chi mu_s + xi = %s +- %s\n", number(fit["offset"]).c_str(),
                    number(fit["offset_se"]).c_str());
    }
    std::printf("paper: Theta %s, chi %s, xi %s\n", number(f["paper"]["Theta"]).c_str(),
                number(f["paper"]["chi"]).c_str(), number(f["paper"]["xi"]).c_str());
    return 0;
  });
}

int cancelCommand(const Args& args) {
  static const char* usage =
      "usage: poreflow cancel JOB | --sweep N [--url URL] [--token T] [--json]\n"
      "Cancels a job (a running one stops at its next step boundary and keeps its checkpoint), or\n"
      "every job of a sweep.\n";
  return guardedRun("cancel", usage, args, [](Common& c) {
    client::DaemonClient daemon(c.url, c.token);
    json r;
    if (c.rest.size() == 2 && c.rest[0] == "--sweep")
      r = daemon.post("/sweeps/" + std::to_string(idArgument(c.rest[1], "--sweep")) + "/cancel", json::object());
    else if (c.rest.size() == 1 && c.rest[0][0] != '-')
      r = daemon.post("/jobs/" + std::to_string(idArgument(c.rest[0], "JOB")) + "/cancel", json::object());
    else throw engine::InputError("give one JOB or --sweep N (poreflow cancel --help)");
    if (c.json) std::cout << r.dump(2) << "\n";
    else if (r.contains("cancelled"))
      std::printf("sweep %lld: %lld job(s) cancelled\n", r["sweep_id"].get<long long>(),
                  r["cancelled"].get<long long>());
    else std::printf("job %lld: cancel requested\n", r["job_id"].get<long long>());
    return 0;
  });
}

int retryCommand(const Args& args) {
  static const char* usage =
      "usage: poreflow retry JOB | --sweep N [--fresh] [--url URL] [--token T] [--json]\n"
      "Queues a failed, lost or cancelled job again (or every such job of sweep N): from its\n"
      "checkpoint, or with --fresh from the start.\n";
  return guardedRun("retry", usage, args, [](Common& c) {
    std::optional<std::int64_t> id, sweep;
    bool fresh = false;
    for (std::size_t k = 0; k < c.rest.size(); ++k) {
      const std::string& a = c.rest[k];
      if (a == "--fresh") fresh = true;
      else if (a == "--sweep" && !sweep && k + 1 < c.rest.size()) sweep = idArgument(c.rest[++k], "--sweep");
      else if (!id && !a.empty() && a[0] != '-') id = idArgument(a, "JOB");
      else throw engine::InputError("unexpected argument '" + a + "'");
    }
    if (id.has_value() == sweep.has_value())
      throw engine::InputError("name one JOB or --sweep N (poreflow retry --help)");
    const std::string path =
        sweep ? "/sweeps/" + std::to_string(*sweep) + "/retry" : "/jobs/" + std::to_string(*id) + "/retry";
    const json r = client::DaemonClient(c.url, c.token).post(path, {{"fresh", fresh}});
    if (c.json) std::cout << r.dump(2) << "\n";
    else if (sweep)
      std::printf("sweep %lld: %lld job(s) queued again%s\n", r["sweep_id"].get<long long>(),
                  r["retried"].get<long long>(), fresh ? " (fresh)" : "");
    else std::printf("job %lld: queued%s\n", r["job_id"].get<long long>(), fresh ? " (fresh)" : "");
    return 0;
  });
}

}  // namespace poreflow::cli
