#include "orchestrator/cli/PointBench.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/core/SimdPath.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/JobSpec.hpp"
#include "engine/io/JsonInput.hpp"
#include "orchestrator/cli/ProgressLine.hpp"

namespace poreflow::cli {

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

/// The fill run's window: the release and a few dozen steps after it. The timed flow extends
/// this run, as a study extends a point.
constexpr double kFillWindow_s = 1e-4;

JobSpec withWindow(json spec, double t_max_s) {
  spec["window"]["t_max_s"] = t_max_s;
  return parseJobSpec(spec);
}

/// The released state and what its fill cost, as kept in the cache.
struct Released {
  std::string checkpoint;
  json record;
  bool cached = false;
};

JobHooks printingHooks() {
  JobHooks hooks;
  const bool tty = ::isatty(fileno(stderr));
  hooks.progress = [tty](const JobProgress& p) {
    std::fprintf(stderr, tty ? "\r%-150s" : "%s\n", progressLine(p).c_str());
    if (tty && p.phase == JobPhase::Done) std::fputc('\n', stderr);
    std::fflush(stderr);
  };
  hooks.warning = [](const std::string& w) { std::fprintf(stderr, "\nporeflow bench: warning: %s\n", w.c_str()); };
  return hooks;
}

RunOptions runOptions(const PointBenchOptions& o) {
  RunOptions r;
  r.threads = o.threads;
  r.progress_every_s = ::isatty(fileno(stderr)) ? 1.0 : 30.0;
  return r;
}

void writeAtomically(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw IoError("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

/// Runs the job to its release (and kFillWindow_s beyond), keeps its last checkpoint and the
/// fill's figures from its result.
Released runFill(const JobSpec& fill_spec, const PointBenchOptions& o) {
  JobHooks hooks = printingHooks();
  Released r;
  hooks.checkpoint = [&](const std::string& bytes) { r.checkpoint = bytes; };
  std::fprintf(stderr, "poreflow bench: point %s: filling (not cached in %s)\n", fill_spec.setup_hash.c_str(),
               o.cache_dir.c_str());
  const JobRun run = runJob(fill_spec, runOptions(o), hooks);
  if (!run.completed || r.checkpoint.empty()) throw IoError("the fill run stopped before its end");
  const json& prov = run.result["provenance"];
  const int threads = prov["threads"].get<int>();
  r.record = {{"setup_hash", fill_spec.setup_hash},
              {"spec", fill_spec.canonical},
              {"poreflow_version", prov["poreflow_version"]},
              {"particles", run.result["particles"]},
              {"threads", threads},
              {"release_wall_s", prov.value("release_wall_s", 0.0)},
              {"fill_core_s", prov.value("release_wall_s", 0.0) * threads},
              {"fill", run.result.value("fill", json(nullptr))},
              {"window_end_s", run.result["window"]["t_end_s"]},
              {"particle_steps", prov["particle_steps"]},
              {"wall_s", prov["wall_s"]}};
  return r;
}

/// The released state from the cache, or from a fill run that fills the cache.
Released released(const JobSpec& fill_spec, const PointBenchOptions& o) {
  const fs::path base = fs::path(o.cache_dir) / ("point-" + fill_spec.setup_hash);
  const fs::path ckpt = base.string() + ".ckpt", record = base.string() + ".json";
  if (!o.refill && fs::exists(ckpt) && fs::exists(record)) {
    Released r;
    std::ifstream in(ckpt, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    r.checkpoint = bytes.str();
    r.record = readJsonFile(record.string());
    r.cached = true;
    std::fprintf(stderr, "poreflow bench: point %s: the released state from %s (--refill to fill again)\n",
                 fill_spec.setup_hash.c_str(), ckpt.c_str());
    return r;
  }
  Released r = runFill(fill_spec, o);
  fs::create_directories(o.cache_dir);
  writeAtomically(ckpt, r.checkpoint);
  writeAtomically(record, r.record.dump(2) + "\n");
  return r;
}

json report(const JobSpec& flow_spec, const Released& r, const JobRun& run, double flow_wall_s) {
  const json& prov = run.result["provenance"];
  const int threads = prov["threads"].get<int>();
  const double flow_s = run.result["window"]["t_end_s"].get<double>() - r.record["window_end_s"].get<double>();
  const double flow_steps = prov["particle_steps"].get<double>() - r.record["particle_steps"].get<double>();
  const double core_s_per_s = flow_s > 0 ? flow_wall_s * threads / flow_s : 0.0;
  const json& fill = r.record["fill"];
  return {{"case", "point"},
          {"spec_hash", flow_spec.hash},
          {"setup_hash", flow_spec.setup_hash},
          {"D_over_dp", flow_spec.D_over_dp},
          {"particles", run.result["particles"]},
          {"dp_mm", run.result["dp_mm"]},
          {"dt_s", run.result["dt_s"]},
          {"threads", threads},
          {"simd", simdPathName(simdPath())},
          {"fill",
           {{"cached", r.cached},
            {"method", fill.is_object() ? fill["method"] : json(nullptr)},
            {"steps", fill.is_object() ? fill["steps"] : json(nullptr)},
            {"threads", r.record["threads"]},
            {"wall_s", r.record["release_wall_s"]},
            {"core_s", r.record["fill_core_s"]},
            {"poreflow_version", r.record["poreflow_version"]}}},
          {"flow",
           {{"simulated_s", flow_s},
            {"wall_s", flow_wall_s},
            {"particle_steps_per_s", flow_wall_s > 0 ? flow_steps / flow_wall_s : 0.0},
            {"core_s_per_simulated_s", core_s_per_s},
            {"core_h_per_simulated_s", core_s_per_s / 3600.0},
            {"exits", run.result["exits"]["count"]}}}};
}

}  // namespace

int pointBench(const PointBenchOptions& o) {
  try {
    const json spec = o.spec_path.empty() ? json{{"D_over_dp", 5.6}} : readJsonFile(o.spec_path);
    const JobSpec fill_spec = withWindow(spec, kFillWindow_s);
    const JobSpec flow_spec = withWindow(spec, kFillWindow_s + o.window_s);
    planJob(flow_spec);  // refuses a point too large before anything runs
    const Released r = released(fill_spec, o);
    JobHooks hooks = printingHooks();
    std::fprintf(stderr, "poreflow bench: point %s: timing %.4g s of flow from the release\n",
                 flow_spec.setup_hash.c_str(), o.window_s);
    const auto start = std::chrono::steady_clock::now();
    const JobRun run = runJob(flow_spec, runOptions(o), hooks, r.checkpoint);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!run.completed) throw IoError("the flow run stopped before its end");
    const json j = report(flow_spec, r, run, wall_s);
    if (o.json) {
      std::cout << j.dump() << std::endl;
      return 0;
    }
    const json& f = j["fill"];
    const json& w = j["flow"];
    std::printf("case point (D/dp %g): %s particles, %d thread(s), dt %.3g s\n", flow_spec.D_over_dp,
                j["particles"].dump().c_str(), j["threads"].get<int>(), j["dt_s"].get<double>());
    std::printf("  fill (%s, %s steps%s): %.0f core-s\n", f["method"].dump().c_str(), f["steps"].dump().c_str(),
                r.cached ? ", cached" : "", f["core_s"].get<double>());
    std::printf("  flow: %.4g s simulated in %.1f s wall: %.3g core-h per simulated s (%.3g p-steps/s)\n",
                w["simulated_s"].get<double>(), wall_s, w["core_h_per_simulated_s"].get<double>(),
                w["particle_steps_per_s"].get<double>());
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow bench: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // a checkpoint, I/O or physics failure of the run
    std::fprintf(stderr, "poreflow bench: point: %s%s\n", e.what(),
                 dynamic_cast<const CheckpointError*>(&e) ? " (--refill fills it again)" : "");
    return 1;
  }
}

}  // namespace poreflow::cli
