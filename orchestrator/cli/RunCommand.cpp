// `poreflow run job.json [--out DIR] [--resume] [--threads T] [--quiet] [--progress-every S]`:
// one job of a study (engine/experiment/Experiment.hpp) with a progress line, the result
// document, the series and periodic checkpoints in DIR; SIGINT / SIGTERM write a checkpoint and
// exit cleanly.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>  // isatty

#include "engine/Checkpoint.hpp"
#include "engine/Error.hpp"
#include "engine/experiment/Experiment.hpp"
#include "orchestrator/cli/Commands.hpp"
#include "orchestrator/cli/Options.hpp"

namespace poreflow::cli {

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;
namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onStopSignal(int) { g_stop.store(true); }

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string clock(double s) {
  if (s < 0) return "?";
  char buf[32];
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

}  // namespace

int runCommand(const Args& args) {
  std::string job_path, out_dir = ".";
  bool resume = false, quiet = false, plan = false;
  std::optional<int> threads;
  std::optional<double> progress_every;
  try {
    for (std::size_t k = 0; k < args.size(); ++k) {
      const std::string& a = args[k];
      auto value = [&]() -> const std::string& { return optionValue(args, k); };
      if (a == "--out") out_dir = value();
      else if (a == "--resume") resume = true;
      else if (a == "--quiet") quiet = true;
      else if (a == "--plan") plan = true;
      else if (a == "--progress-every") {
        progress_every = numberOption(a, value());
        if (!(*progress_every >= 0.0)) throw InputError("--progress-every must be >= 0 seconds");
      }
      else if (a == "--threads") {
        const long long t = integerOption(a, value());
        if (t < 1 || t > 256) throw InputError("--threads must lie in [1, 256]");
        threads = static_cast<int>(t);
      } else if (!a.empty() && a[0] == '-') throw InputError("unknown option '" + a + "'");
      else if (job_path.empty()) job_path = a;
      else throw InputError("one job file only (got '" + job_path + "' and '" + a + "')");
    }
    if (job_path.empty())
      throw InputError("usage: poreflow run JOB.json [--out DIR] [--resume] [--threads T] [--quiet] [--progress-every S] [--plan]");
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow run: %s\n", e.what());
    return 2;
  }

  JobSpec spec;
  try {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(readFile(job_path));
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(job_path + ": not valid JSON (" + e.what() + ")");
    }
    if (threads && j.is_object()) j["threads"] = *threads;
    spec = parseJobSpec(j);
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow run: %s\n", e.what());
    return 2;
  }

  if (plan) {
    // The job's size without running it: one JSON object on stdout.
    const JobPlan p = planJob(spec);
    const nlohmann::json j = {{"spec_hash", spec.hash},
                              {"frame", p.frame},
                              {"D_mm", 1e3 * p.D_m},
                              {"dp_mm", 1e3 * p.dp_m},
                              {"particles", p.particles},
                              {"dt_s", p.dt_s},
                              {"box_height_mm", 1e3 * p.box_height_m},
                              {"steps_per_simulated_s", p.steps_per_simulated_s},
                              {"particle_steps_per_simulated_s", p.steps_per_simulated_s * static_cast<double>(p.particles)}};
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }

  const fs::path dir(out_dir);
  fs::create_directories(dir);
  const fs::path ckpt = dir / "checkpoint.pfjob";
  std::optional<std::string> from;
  if (resume) {
    if (!fs::exists(ckpt)) {
      std::fprintf(stderr, "poreflow run: --resume: no checkpoint %s\n", ckpt.c_str());
      return 2;
    }
    from = readFile(ckpt);
  }
  writeFileAtomically((dir / "job.json").string(), spec.canonical.dump(2) + "\n");

  std::signal(SIGINT, onStopSignal);
  std::signal(SIGTERM, onStopSignal);
  const bool tty = ::isatty(fileno(stderr));
  JobHooks hooks;
  hooks.cancel = &g_stop;
  hooks.progress_every_s = progress_every.value_or(tty ? 1.0 : 10.0);
  hooks.progress = [&](const JobProgress& p) {
    if (quiet) return;
    char line[320];
    if (p.phase == "flowing" || p.phase == "done")
      std::snprintf(line, sizeof line,
                    "[%s] t = %.4f / %.4g s  exits %llu  clogs %llu  Q %.3g kg/s  %zu particles  %.3g p-steps/s  ETA %s",
                    p.phase.c_str(), p.sim_time_s, p.target_s, static_cast<unsigned long long>(p.exits),
                    static_cast<unsigned long long>(p.clogs), p.Q_kg_per_s, p.particles,
                    p.particle_steps_per_s, clock(p.eta_s).c_str());
    else
      std::snprintf(line, sizeof line, "[%s] t = %.4f s  %zu particles  KE/(m g dp) %.3g  %.3g p-steps/s",
                    p.phase.c_str(), p.sim_time_s, p.particles, p.ke_ratio, p.particle_steps_per_s);
    std::fprintf(stderr, tty ? "\r%-150s" : "%s\n", line);
    if (tty && p.phase == "done") std::fputc('\n', stderr);
    std::fflush(stderr);
  };
  hooks.checkpoint = [&](const std::string& bytes) { writeFileAtomically(ckpt.string(), bytes); };

  try {
    const JobRun run = runJob(spec, hooks, from);
    if (!run.completed) {
      if (tty && !quiet) std::fputc('\n', stderr);
      if (run.checkpointed)
        std::fprintf(stderr, "poreflow run: stopped; checkpoint in %s (continue with --resume)\n", ckpt.c_str());
      else
        std::fprintf(stderr, "poreflow run: stopped during the fill; nothing to resume, run the job again\n");
      return 0;
    }
    writeFileAtomically((dir / "series.json").string(), run.series.dump() + "\n");
    writeFileAtomically((dir / "result.json").string(), run.result.dump(2) + "\n");
    std::fprintf(stderr, "poreflow run: %s, %llu exits, %llu clogs, state %s; result in %s\n",
                 run.result["window"]["ended_by"].get<std::string>().c_str(),
                 run.result["exits"]["count"].get<unsigned long long>(),
                 run.result["clogs"]["n_clogs"].get<unsigned long long>(),
                 run.result["state"].get<std::string>().c_str(), (dir / "result.json").c_str());
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow run: %s\n", e.what());
    return 2;
  } catch (const CheckpointError& e) {
    std::fprintf(stderr, "poreflow run: %s\n", e.what());
    return 2;
  }
  return 0;
}

}  // namespace poreflow::cli
