#include "engine/bench/FrameBench.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/frame/VoronoiFrame.hpp"

namespace poreflow::engine::frame {

namespace {
/// Bump when the recipe or the engine's physics changes, to invalidate cached beds.
constexpr int kFrameBedCacheVersion = 4;

bool isDefault(const FrameBedSpec& s) {
  const FrameBedSpec d;
  return s.particles == d.particles;
}
}  // namespace

SimulationConfig frameBenchConfig() {
  SimulationConfig c = benchConfig();
  c.box.hi_m.z() = 90e-3;
  return c;
}

std::unique_ptr<Simulation> makeFrameBedStart(ThreadPool& pool, const std::string& cache_dir,
                                              const std::function<void(const std::string&)>& log,
                                              const FrameBedSpec& spec) {
  namespace fs = std::filesystem;
  const bool cached = isDefault(spec);
  const fs::path path = fs::path(cache_dir) / ("frame-bed-v" + std::to_string(kFrameBedCacheVersion) + ".ckpt");
  if (cached && fs::exists(path)) {
    try {
      auto sim = loadCheckpoint(path.string(), pool);
      if (log) log("frame: loaded filled frame from " + path.string());
      return sim;
    } catch (const CheckpointError& e) {
      if (log) log(std::string("frame: cached bed unusable (") + e.what() + "), rebuilding it");
    }
  }
  const SimulationConfig c = frameBenchConfig();
  FrameSpec fs_spec;  // the paper's default frame
  fs_spec.periodic_y = true;
  fs_spec.seed = 1;
  auto sim = std::make_unique<Simulation>(c, pool);
  sim->setFrame(std::make_shared<Frame>(buildVoronoiFrame(fs_spec)), 0);
  if (log)
    log("frame: filling the frame with " + std::to_string(spec.particles) + " spheres" +
        (cached ? " (once; cached in " + path.string() + ")" : ""));
  // As the experiment fills its box (Insertion.hpp): the pores by rounds, the rest above.
  FrameFillSpec fill;
  fill.count = spec.particles;
  fill.radius_m = 0.5 * kBenchDiameter_m;
  fill.frame_top_m = fs_spec.box_m.z();
  fill.frame_pore_volume_m3 = fs_spec.box_m.prod() - sim->frame()->strutVolume_m3();
  fill.round_settle_steps = static_cast<std::uint64_t>(std::sqrt(2.0 * fs_spec.spacing_z_m / kG_m_per_s2) / c.dt_s);
  const FrameFillResult filled = fillFrameThenAbove(*sim, fill);
  if (log)
    log("frame: " + std::to_string(filled.in_frame) +
        " spheres in the frame, the rest above it up to z = " + std::to_string(1e3 * filled.top_m) + " mm");
  SettleSpec settle_spec;
  // Looser than the bed's 1e-5 (BenchCases.cpp): the filled frame creeps on for long
  // (docs/benchmarks.md, the frame case) as spheres above it settle into pores the rounds left
  // loose; for timing a full frame, 1e-3 (rms speed ~4% of sqrt(g dp)) is at rest.
  settle_spec.ke_ratio = 1e-3;
  settle_spec.min_steps = 20000;
  settle_spec.check_every = 2000;
  settle_spec.max_steps = 400000;
  const auto start = std::chrono::steady_clock::now();
  const SettleResult r = settle(*sim, settle_spec, [&](const SettleResult& now) {
    if (!log) return true;
    char buf[200];
    std::snprintf(buf, sizeof buf, "frame: settling, step %llu, t = %.4f s, KE/(m g dp) = %.3g, %.0f s",
                  static_cast<unsigned long long>(now.steps), sim->time(), now.ke_ratio,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    log(buf);
    return true;
  });
  if (!r.settled) throw SettleError("frame: the filled frame did not settle within the step limit");
  if (cached) {
    fs::create_directories(cache_dir);
    saveCheckpoint(*sim, path.string());
  }
  return sim;
}

std::unique_ptr<Simulation> makeFrameStart(ThreadPool& pool, const std::string& cache_dir,
                                           const std::function<void(const std::string&)>& log,
                                           const FrameBedSpec& spec) {
  const auto bed = makeFrameBedStart(pool, cache_dir, log, spec);
  SimulationConfig c = frameBenchConfig();
  c.walls.clear();  // the plate is removed
  c.box.lo_m.z() = -3e-3;
  auto sim = std::make_unique<Simulation>(c, pool);
  sim->setFrame(bed->sharedFrame(), 0);
  const ParticleStore& p = bed->particles();
  for (ParticleIndex i = 0; i < p.size(); ++i)
    sim->addParticle(p.position(i), p.velocity(i), p.omega(i), p.radius[i], p.material[i]);
  return sim;
}

}  // namespace poreflow::engine::frame
