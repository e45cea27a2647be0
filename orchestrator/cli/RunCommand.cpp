// `poreflow run JOB.json [options]`: one job of a study (engine/experiment/Experiment.hpp) in a
// job directory (orchestrator/jobdir/JobDirectory.hpp), with progress lines, the result
// document, the series and checkpoints; SIGINT / SIGTERM write a checkpoint and exit 75.
#include <unistd.h>  // isatty
#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/bench/LiggghtsExport.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/JobState.hpp"
#include "engine/io/JsonInput.hpp"
#include "orchestrator/cli/Commands.hpp"
#include "orchestrator/cli/Options.hpp"
#include "orchestrator/cli/ProgressLine.hpp"
#include "orchestrator/jobdir/FillCache.hpp"
#include "orchestrator/jobdir/JobDirectory.hpp"

namespace poreflow::cli {

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onStopSignal(int) { g_stop.store(true); }

constexpr const char* kUsage =
    "usage: poreflow run JOB.json [--out DIR] [--resume] [--threads T] [--checkpoint-every S]\n"
    "                    [--progress-every S] [--vtk-every S] [--quiet] [--plan]\n"
    "                    [--write-liggghts-at-release PREFIX] [--fills DIR]\n"
    "Runs one job (schema/job.schema.json; lengths in mm) in the job directory DIR (default .):\n"
    "job.json, checkpoint.pfjob, series.json, result.json, progress.log, vtk/. SIGINT and SIGTERM\n"
    "write a checkpoint and stop.\n"
    "  --resume              continue from DIR's checkpoint; with a longer window, extend the\n"
    "                        finished run from its last state\n"
    "  --threads T           engine threads (at most the CPUs this process may use; results do\n"
    "                        not depend on it)\n"
    "  --checkpoint-every S  wall-clock seconds between checkpoints (default 300)\n"
    "  --progress-every S    wall-clock seconds between progress lines (default 1 on a terminal, 10)\n"
    "  --vtk-every S         particle snapshots every S simulated seconds into DIR/vtk (metres)\n"
    "  --quiet               no progress lines\n"
    "  --write-liggghts-at-release PREFIX\n"
    "                        at the release, write the settled bed as PREFIX.data (LIGGGHTS\n"
    "                        atom_style granular), the frame as PREFIX.stl and the run's settings\n"
    "                        (dt, skin, box, material) as PREFIX.json\n"
    "  --fills DIR           keep the settled fill in DIR by the hash of its inputs, and start\n"
    "                        from the one kept there when this job's fill is (the same result)\n"
    "  --plan                print the job's size (cells, D, dp, particles, dt, particle-steps)\n"
    "                        estimated from the lattice, at once, and run nothing\n"
    "Exit status: 0 completed; 75 stopped, resumable with --resume (a batch system requeues);\n"
    "2 refused before any work (bad input or checkpoint, another job's directory, a directory in\n"
    "use); 1 the run failed (blow-up, the bed did not settle, I/O).\n";

constexpr int kExitStopped = 75;  // EX_TEMPFAIL: "try again later", what batch systems requeue on

struct RunArgs {
  std::string job_path, out_dir = ".", liggghts_prefix, fills_dir;
  bool resume = false, quiet = false, plan = false;
  RunOptions options;
  std::optional<double> progress_every;
};

double secondsOption(const std::string& a, const std::string& v, double lo) {
  const double s = numberOption(a, v);
  if (!(s >= lo)) throw InputError(a + " must be >= " + std::to_string(lo) + " seconds (got " + v + ")");
  return s;
}

RunArgs parseArgs(const Args& args) {
  RunArgs r;
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    auto value = [&]() -> const std::string& { return optionValue(args, k); };
    if (a == "--out") r.out_dir = value();
    else if (a == "--resume") r.resume = true;
    else if (a == "--quiet") r.quiet = true;
    else if (a == "--plan") r.plan = true;
    else if (a == "--write-liggghts-at-release") r.liggghts_prefix = value();
    else if (a == "--fills") {
      r.fills_dir = value();
      if (r.fills_dir.empty()) throw InputError("--fills must name a directory (got an empty path)");
    } else if (a == "--progress-every") r.progress_every = secondsOption(a, value(), 0.0);
    else if (a == "--checkpoint-every") r.options.checkpoint_every_s = secondsOption(a, value(), 1.0);
    else if (a == "--vtk-every") r.options.vtk_every_s = secondsOption(a, value(), 1e-9);
    else if (a == "--threads") {
      const long long t = integerOption(a, value());
      if (t < 1 || t > 256) throw InputError("--threads must lie in [1, 256]");
      r.options.threads = static_cast<int>(t);
    } else if (!a.empty() && a[0] == '-') throw InputError("unknown option '" + a + "'");
    else if (r.job_path.empty()) r.job_path = a;
    else throw InputError("one job file only (got '" + r.job_path + "' and '" + a + "')");
  }
  if (r.job_path.empty()) throw InputError("no job file\n" + std::string(kUsage));
  return r;
}

/// Before anything is written: the directory is this job's, and a checkpoint to resume from is
/// whole and of this job (or of a shorter window of it).
std::optional<std::string> checkedResume(const jobdir::JobDirectory& dir, const JobSpec& spec, bool resume) {
  dir.checkHolds(spec, resume);
  if (!resume) return std::nullopt;
  std::optional<std::string> bytes = dir.readCheckpoint();
  if (!bytes) {
    std::fprintf(stderr,
                 "poreflow run: --resume: no checkpoint in %s (the run stopped before its first one); "
                 "starting the job over\n",
                 dir.path().c_str());
    return std::nullopt;
  }
  continuesFrom(spec, unpackJobCheckpoint(*bytes, dir.checkpointFile().string()));
  return bytes;
}

/// The released bed for LIGGGHTS (tests/validation/liggghts/compare_discharge.sh): the
/// particles, the frame, and what its deck must set to match.
void writeReleasedState(const Simulation& sim, const std::string& prefix) {
  writeLiggghtsData(sim, prefix + ".data", "a job's settled bed at the release");
  if (sim.frame()) writeLiggghtsFrameMesh(sim, prefix + ".stl", "frame");
  const SimulationConfig& c = sim.config();
  const Material& m = c.materials.at(0);
  const nlohmann::json settings = {{"time_s", sim.time()},
                                   {"dt_s", c.dt_s},
                                   {"skin_m", c.skin_m},
                                   {"box_lo_m", {c.box.lo_m.x(), c.box.lo_m.y(), c.box.lo_m.z()}},
                                   {"box_hi_m", {c.box.hi_m.x(), c.box.hi_m.y(), c.box.hi_m.z()}},
                                   {"particles", sim.particles().size()},
                                   {"E_Pa", m.youngs_modulus_Pa},
                                   {"nu", m.poisson_ratio},
                                   {"e", m.restitution},
                                   {"mu_s", m.sliding_friction},
                                   {"mu_r", m.rolling_friction},
                                   {"rho_kg_m3", m.density_kg_m3}};
  std::ofstream out(prefix + ".json");
  out << settings.dump(2) << '\n';
  if (!out) throw IoError("cannot write " + prefix + ".json");
}

int runInDirectory(const RunArgs& a, const JobSpec& spec) {
  jobdir::JobDirectory dir(a.out_dir, !a.resume);  // a resume finds its directory, or changes nothing
  const std::optional<std::string> from = checkedResume(dir, spec, a.resume);
  dir.writeJob(spec);
  RunOptions options = a.options;
  if (options.vtk_every_s > 0) {
    std::filesystem::create_directories(dir.vtkDir());
    options.vtk_dir = dir.vtkDir().string();
  }
  const bool tty = ::isatty(fileno(stderr));
  options.progress_every_s = a.progress_every.value_or(tty ? 1.0 : 10.0);

  std::signal(SIGINT, onStopSignal);
  std::signal(SIGTERM, onStopSignal);
  JobHooks hooks;
  hooks.cancel = &g_stop;
  bool log_failed = false;
  hooks.progress = [&](const JobProgress& p) {
    try {
      dir.appendLog(p.toJson().dump());
    } catch (const IoError& e) {
      if (!log_failed) std::fprintf(stderr, "poreflow run: warning: %s\n", e.what());
      log_failed = true;
    }
    if (a.quiet) return;
    printProgress(p, tty);
  };
  hooks.checkpoint = [&](const std::string& bytes) { dir.writeCheckpoint(bytes); };
  if (!a.liggghts_prefix.empty())
    hooks.released = [&](const Simulation& sim) { writeReleasedState(sim, a.liggghts_prefix); };
  hooks.warning = [&](const std::string& w) { std::fprintf(stderr, "\nporeflow run: warning: %s\n", w.c_str()); };
  if (!a.fills_dir.empty()) hooks.fills = jobdir::FillCache(a.fills_dir).store();

  const JobRun run = runJob(spec, options, hooks, from);
  if (!run.completed) {
    if (tty && !a.quiet) std::fputc('\n', stderr);
    if (run.checkpointed)
      std::fprintf(stderr, "poreflow run: stopped; checkpoint in %s (continue with --resume)\n",
                   dir.checkpointFile().c_str());
    else
      std::fprintf(stderr,
                   "poreflow run: stopped before its first checkpoint; nothing to keep, --resume starts it over\n");
    return kExitStopped;
  }
  dir.writeResult(run.result, run.series);
  std::fprintf(stderr, "poreflow run: %s, %llu exits, %llu clogs, state %s; result in %s\n",
               run.result["window"]["ended_by"].get<std::string>().c_str(),
               run.result["exits"]["count"].get<unsigned long long>(),
               run.result["clogs"]["n_clogs"].get<unsigned long long>(), run.result["state"].get<std::string>().c_str(),
               dir.resultFile().c_str());
  return 0;
}

}  // namespace

int runCommand(const Args& args) {
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  try {
    const RunArgs a = parseArgs(args);
    const JobSpec spec = parseJobSpec(readJsonFile(a.job_path));
    const JobPlan plan = planJob(spec);  // refuses a job too large before anything is written
    if (a.plan) {
      nlohmann::json j = plan.toJson();
      j["spec_hash"] = spec.hash;
      std::printf("%s\n", j.dump().c_str());
      return 0;
    }
    return runInDirectory(a, spec);
  } catch (const InputError& e) {  // InitialStateError too: the placement, not the run, is at fault
    std::fprintf(stderr, "poreflow run: %s\n", e.what());
    return 2;
  } catch (const CheckpointError& e) {
    std::fprintf(stderr, "poreflow run: %s\n", e.what());
    return 2;
  } catch (const jobdir::JobDirectoryBusy& e) {
    std::fprintf(stderr, "poreflow run: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // BlowUpError, SettleError, IoError, ...
    std::fprintf(stderr, "poreflow run: the run failed: %s\n", e.what());
    return 1;
  }
}

}  // namespace poreflow::cli
