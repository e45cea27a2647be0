#include "orchestrator/cli/PointBench.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "engine/core/Checkpoint.hpp"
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
  hooks.progress = [tty](const JobProgress& p) { printProgress(p, tty); };
  hooks.warning = [](const std::string& w) { std::fprintf(stderr, "\nporeflow bench: warning: %s\n", w.c_str()); };
  return hooks;
}

RunOptions runOptions(const PointBenchOptions& o) {
  RunOptions r;
  r.threads = o.threads;
  r.progress_every_s = ::isatty(fileno(stderr)) ? 1.0 : 30.0;
  return r;
}

/// Runs the job to its release (and kFillWindow_s beyond), keeps its last checkpoint and the
/// fill's figures from its result.
Released runFill(const JobSpec& fill_spec, const PointBenchOptions& o) {
  JobHooks hooks = printingHooks();
  Released r;
  hooks.checkpoint = [&](const std::string& bytes) { r.checkpoint = bytes; };
  std::fprintf(stderr, "poreflow bench: point %s: filling (%s in %s)\n", fill_spec.setup_hash.c_str(),
               o.refill ? "--refill" : "not cached", o.cache_dir.c_str());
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
              {"window_end_s", run.result["window"]["t_end_s"]}};
  return r;
}

/// The cached released state, or nullopt when it is missing or its record is not one this
/// command wrote (then the fill runs again).
std::optional<Released> fromCache(const fs::path& ckpt, const fs::path& record) {
  if (!fs::exists(ckpt) || !fs::exists(record)) return std::nullopt;
  try {
    Released r;
    r.record = readJsonFile(record.string());
    for (const char* key : {"threads", "release_wall_s", "fill_core_s"})
      if (!r.record.at(key).is_number()) return std::nullopt;
    if (!r.record.contains("fill")) return std::nullopt;
    std::ifstream in(ckpt, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    r.checkpoint = bytes.str();
    r.cached = true;
    return r;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

/// The released state from the cache, or from a fill run that fills the cache. The directory is
/// made before the fill, so that an unwritable cache fails at once rather than after it.
Released released(const JobSpec& fill_spec, const PointBenchOptions& o) {
  const fs::path base = fs::path(o.cache_dir) / ("point-" + fill_spec.setup_hash);
  const fs::path ckpt = base.string() + ".ckpt", record = base.string() + ".json";
  if (!o.refill)
    if (auto r = fromCache(ckpt, record)) {
      std::fprintf(stderr,
                   "poreflow bench: point %s: the released state from %s (filled by %s; --refill to fill again)\n",
                   fill_spec.setup_hash.c_str(), ckpt.c_str(), r->record.value("poreflow_version", "?").c_str());
      return *r;
    }
  fs::create_directories(o.cache_dir);
  fs::remove(record);  // a checkpoint is never paired with another fill's figures
  Released r = runFill(fill_spec, o);
  writeFileAtomically(ckpt.string(), r.checkpoint);
  writeFileAtomically(record.string(), r.record.dump(2) + "\n");
  return r;
}

json report(const JobSpec& flow_spec, const Released& r, const JobRun& run, double session_wall_s) {
  const json& prov = run.result.at("provenance");
  const int threads = prov.at("threads").get<int>();
  const double flow_s = run.flow_simulated_s, wall_s = run.flow_wall_s;
  if (!(flow_s > 0 && wall_s > 0))
    throw IoError("no flow was timed (" + std::to_string(flow_s) + " s simulated): the cached run had ended (" +
                  run.result.at("window").at("ended_by").get<std::string>() + ")");
  const double particles = run.result.at("particles").get<double>();
  const double core_s_per_s = wall_s * threads / flow_s;
  const json& fill = r.record.at("fill");
  return {{"case", "point"},
          {"spec_hash", flow_spec.hash},
          {"setup_hash", flow_spec.setup_hash},
          {"D_over_dp", flow_spec.D_over_dp},
          {"particles", run.result.at("particles")},
          {"dp_mm", run.result.at("dp_mm")},
          {"dt_s", run.result.at("dt_s")},
          {"threads", threads},
          {"simd", simdPathName(simdPath())},
          {"fill",
           {{"cached", r.cached},
            {"method", fill.is_object() ? fill.at("method") : json(nullptr)},
            {"steps", fill.is_object() ? fill.at("steps") : json(nullptr)},
            {"threads", r.record.at("threads")},
            {"wall_s", r.record.at("release_wall_s")},
            {"core_s", r.record.at("fill_core_s")},
            {"poreflow_version", r.record.value("poreflow_version", json(nullptr))}}},
          {"flow",
           {{"simulated_s", flow_s},
            {"wall_s", wall_s},
            {"session_wall_s", session_wall_s},
            {"particle_steps_per_s", particles * flow_s / run.result.at("dt_s").get<double>() / wall_s},
            {"core_s_per_simulated_s", core_s_per_s},
            {"core_h_per_simulated_s", core_s_per_s / 3600.0},
            {"exits", run.result.at("exits").at("count")}}}};  // since the release: the same on every run
}

}  // namespace

int pointBench(const PointBenchOptions& o) {
  try {
    const json spec = o.spec_path.empty() ? json{{"D_over_dp", 5.6}} : readJsonFile(o.spec_path);
    const JobSpec fill_spec = withWindow(spec, kFillWindow_s);
    const JobSpec flow_spec = withWindow(spec, kFillWindow_s + o.window_s);
    planJob(flow_spec);  // refuses a point too large before anything runs
    if (flow_spec.U0_m_per_s)
      throw InputError(
          "--case point: a plate-controlled job (U0_m_per_s) cannot be extended from its release; "
          "time an open outlet");
    const Released r = released(fill_spec, o);
    const JobHooks hooks = printingHooks();
    std::fprintf(stderr, "poreflow bench: point %s: timing %.4g s of flow from the release\n",
                 flow_spec.setup_hash.c_str(), o.window_s);
    const auto start = std::chrono::steady_clock::now();
    const JobRun run = runJob(flow_spec, runOptions(o), hooks, r.checkpoint);
    const double session_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!run.completed) throw IoError("the flow run stopped before its end");
    const json j = report(flow_spec, r, run, session_s);
    if (o.json) {
      std::cout << j.dump() << std::endl;
      return 0;
    }
    const json& f = j["fill"];
    const json& w = j["flow"];
    std::printf("case point (D/dp %g): %s particles, %d thread(s), dt %.3g s\n", flow_spec.D_over_dp,
                j["particles"].dump().c_str(), j["threads"].get<int>(), j["dt_s"].get<double>());
    std::printf("  fill (%s, %s steps, %s thread(s)%s, %s): %.0f core-s\n", f["method"].dump().c_str(),
                f["steps"].dump().c_str(), f["threads"].dump().c_str(), r.cached ? ", cached" : "",
                f["poreflow_version"].dump().c_str(), f["core_s"].get<double>());
    std::printf("  flow: %.4g s simulated in %.1f s wall: %.3g core-h per simulated s (%.3g p-steps/s)\n",
                w["simulated_s"].get<double>(), w["wall_s"].get<double>(), w["core_h_per_simulated_s"].get<double>(),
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
