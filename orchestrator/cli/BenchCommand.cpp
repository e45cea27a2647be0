#include <algorithm>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "engine/bench/BenchCases.hpp"
#include "engine/bench/FrameBench.hpp"
#include "engine/bench/LiggghtsExport.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/SimdPath.hpp"
#include "orchestrator/cli/Commands.hpp"
#include "orchestrator/cli/Options.hpp"
#include "orchestrator/cli/PointBench.hpp"

namespace poreflow::cli {

using namespace poreflow::engine;

namespace {
constexpr const char* kUsage =
    "usage: poreflow bench --case bed|pour|orifice|frame [--threads T] [--steps S] [--json]\n"
    "                      [--cache-dir DIR] [--simd baseline|avx2|avx512] [--write-liggghts-data FILE]\n"
    "                      [--write-liggghts-mesh FILE.stl]\n"
    "       poreflow bench --case point [--spec JOB.json] [--window-s W] [--refill] [--threads T]\n"
    "                      [--cache-dir DIR] [--simd P] [--json]\n"
    "Times the engine on a fixed case (docs/benchmarks.md) and prints particle-steps per second\n"
    "(--json: one JSON object). The settled starts are cached in DIR (default: the user's cache).\n"
    "The point case runs one job as poreflowd does (default {\"D_over_dp\": 5.6}, the paper's scale,\n"
    "~75,000 spheres): the core-seconds of its fill (once; the released state is cached) and the\n"
    "core-seconds per simulated second of W of flow from the release (default 0.01 s).\n"
    "  --threads T    threads of the engine's pool, 1-256 (default 1)\n"
    "  --steps S      steps timed (default 2000; pour 5000)\n"
    "  --simd P       the pair kernel's instructions: baseline (any x86-64), avx2 or avx512\n"
    "                 (default: the widest the machine has); all give the same bits (docs/engine.md)\n"
    "  --write-liggghts-data FILE, --write-liggghts-mesh FILE.stl\n"
    "                 the same start for LIGGGHTS (metres), as tests/bench/compare_liggghts.sh uses\n"
    "Exit status: 0 done; 1 the run failed; 2 bad usage.\n";
}  // namespace

int benchCommand(const Args& args) {
  if (wantsHelp(args)) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  std::string case_name, cache_dir = defaultCacheDir(), liggghts_data, liggghts_mesh, simd;
  int threads = 1;
  long long steps = -1;
  bool json = false;
  PointBenchOptions point;
  bool window_given = false;
  auto value = [&](std::size_t& k) -> const std::string& { return optionValue(args, k); };
  try {
    for (std::size_t k = 0; k < args.size(); ++k) {
      const std::string& a = args[k];
      if (a == "--case") case_name = value(k);
      else if (a == "--threads") threads = static_cast<int>(std::clamp(integerOption(a, value(k)), -1LL, 100000LL));
      else if (a == "--steps") steps = integerOption(a, value(k));
      else if (a == "--json") json = true;
      else if (a == "--cache-dir") cache_dir = value(k);
      else if (a == "--simd") simd = value(k);
      else if (a == "--write-liggghts-data") liggghts_data = value(k);
      else if (a == "--write-liggghts-mesh") liggghts_mesh = value(k);
      else if (a == "--spec") point.spec_path = value(k);
      else if (a == "--window-s") point.window_s = numberOption(a, value(k)), window_given = true;
      else if (a == "--refill") point.refill = true;
      else {
        std::fprintf(stderr, "poreflow bench: unknown option '%s'\n", a.c_str());
        return 2;
      }
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow bench: %s\n", e.what());
    return 2;
  }
  if (case_name != "bed" && case_name != "pour" && case_name != "orifice" && case_name != "frame" &&
      case_name != "point") {
    std::fputs("poreflow bench: --case must be bed, pour, orifice, frame or point\n", stderr);
    return 2;
  }
  const bool point_case = case_name == "point";
  if (!point_case && (!point.spec_path.empty() || point.refill || window_given)) {
    std::fputs("poreflow bench: --spec, --window-s and --refill are options of --case point\n", stderr);
    return 2;
  }
  if (point_case && (steps != -1 || !liggghts_data.empty() || !liggghts_mesh.empty())) {
    std::fputs("poreflow bench: --case point times a window (--window-s), not --steps, and writes no LIGGGHTS input\n",
               stderr);
    return 2;
  }
  if (!(point.window_s > 0 && point.window_s <= 100)) {
    std::fputs("poreflow bench: --window-s must lie in (0, 100] seconds\n", stderr);
    return 2;
  }
  if (threads < 1 || threads > 256) {
    std::fputs("poreflow bench: --threads must lie in [1, 256]\n", stderr);
    return 2;
  }
  if (!simd.empty()) {
    const std::optional<SimdPath> path = simdPathNamed(simd);
    if (!path) {
      std::fprintf(stderr, "poreflow bench: --simd must be baseline, avx2 or avx512 (got '%s')\n", simd.c_str());
      return 2;
    }
    try {
      setSimdPath(*path);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "poreflow bench: --simd: %s\n", e.what());
      return 2;
    }
  }
  if (point_case) {
    point.threads = threads;
    point.cache_dir = cache_dir;
    point.json = json;
    return pointBench(point);
  }
  if (steps == -1) steps = case_name == "pour" ? 5000 : 2000;
  if (steps < 1) {
    std::fputs("poreflow bench: --steps must be >= 1\n", stderr);
    return 2;
  }

  ThreadPool pool(threads);
  auto log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const bool has_mesh = case_name == "orifice" || case_name == "frame";
  if (!liggghts_mesh.empty() && !has_mesh) {
    std::fprintf(stderr, "poreflow bench: --write-liggghts-mesh: the %s case has no frame or plate\n",
                 case_name.c_str());
    return 2;
  }
  std::unique_ptr<Simulation> sim = case_name == "bed"       ? makeBedStart(pool, cache_dir, log)
                                    : case_name == "orifice" ? makeOrificeStart(pool, cache_dir, log)
                                    : case_name == "frame"   ? frame::makeFrameStart(pool, cache_dir, log)
                                                             : makePourStart(pool);
  if (!liggghts_data.empty()) writeLiggghtsData(*sim, liggghts_data, "bench case " + case_name);
  if (!liggghts_mesh.empty()) writeLiggghtsFrameMesh(*sim, liggghts_mesh, case_name);
  const std::optional<double> remove_below = has_mesh ? std::optional<double>(-2e-3) : std::nullopt;
  BenchResult r = timeSteps(*sim, case_name, static_cast<std::uint64_t>(steps), remove_below);
  r.threads = threads;
  if (json) {
    nlohmann::json j = {{"case", r.case_name},
                        {"particles", r.particles},
                        {"steps", r.steps},
                        {"threads", r.threads},
                        {"simd", simdPathName(simdPath())},
                        {"dt_s", r.dt_s},
                        {"wall_s", r.wall_s},
                        {"particle_steps_per_second", r.particle_steps_per_second},
                        {"neighbour_s", r.phases.neighbour_s},
                        {"force_s", r.phases.force_s},
                        {"integrate_s", r.phases.integrate_s},
                        {"rebuilds", r.rebuilds},
                        {"pairs", r.pairs},
                        {"crossing_pairs", r.crossing_pairs}};
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("case %s: %zu particles, %llu steps, %d thread(s), %s pair kernel, dt %.3g s\n", r.case_name.c_str(),
                r.particles, static_cast<unsigned long long>(r.steps), r.threads, simdPathName(simdPath()), r.dt_s);
    std::printf(
        "  %.3g particle-steps/s  (wall %.2f s: neighbour %.2f s, force %.2f s, integrate %.2f s; %llu rebuilds)\n",
        r.particle_steps_per_second, r.wall_s, r.phases.neighbour_s, r.phases.force_s, r.phases.integrate_s,
        static_cast<unsigned long long>(r.rebuilds));
  }
  return 0;
}

}  // namespace poreflow::cli
