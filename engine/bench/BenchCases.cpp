#include "engine/bench/BenchCases.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Insertion.hpp"

namespace poreflow::engine {

namespace {
/// Bump when the bed's recipe or the engine's physics changes, to invalidate cached beds.
constexpr int kBedCacheVersion = 2;

void insertPour(Simulation& sim) {
  InsertionSpec spec;
  spec.count = kBenchParticles;
  spec.radius_m = 0.5 * kBenchDiameter_m;
  spec.region_lo_m = Vec3(0.0, 0.0, 0.0);
  spec.region_hi_m = Vec3(6e-3, 3e-3, kBenchPourTop_m);
  insertRandom(sim, spec);
}
}  // namespace

SimulationConfig benchConfig() {
  SimulationConfig c;
  Material m;
  m.name = "paper";  // Table I of the paper; mu_s = 0.3, e = 0.6
  c.materials = {m};
  c.box.lo_m = Vec3(0.0, 0.0, 0.0);
  c.box.hi_m = Vec3(6e-3, 3e-3, 62e-3);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Open};
  Wall floor;
  floor.name = "floor";
  floor.point_m = Vec3::Zero();
  floor.normal = Vec3::UnitZ();
  c.walls = {floor};
  c.dt_s = kBenchDt_s;
  c.skin_m = 0.1 * kBenchDiameter_m;
  c.seed = 1;
  return c;
}

std::unique_ptr<Simulation> makePourStart(ThreadPool& pool) {
  auto sim = std::make_unique<Simulation>(benchConfig(), pool);
  insertPour(*sim);
  return sim;
}

std::unique_ptr<Simulation> makeBedStart(ThreadPool& pool, const std::string& cache_dir,
                                         const std::function<void(const std::string&)>& log) {
  namespace fs = std::filesystem;
  const fs::path path = fs::path(cache_dir) / ("bed-v" + std::to_string(kBedCacheVersion) + ".ckpt");
  if (fs::exists(path)) {
    try {
      auto sim = loadCheckpoint(path.string(), pool);
      if (log) log("bed: loaded settled bed from " + path.string());
      return sim;
    } catch (const CheckpointError& e) {
      if (log) log(std::string("bed: cached bed unusable (") + e.what() + "), rebuilding it");
    }
  }
  auto sim = makePourStart(pool);
  if (log)
    log("bed: pouring and settling " + std::to_string(kBenchParticles) + " spheres (once; cached in " + path.string() +
        ")");
  SettleSpec spec;
  // 1e-5 m g dp per particle (rms speed ~0.4% of sqrt(g dp)): this bed, held loose by rolling
  // resistance, keeps compacting slowly (docs/benchmarks.md, the bed case) and reaches 1e-6
  // only after a much longer time; for timing a static bed 1e-5 is at rest.
  spec.ke_ratio = 1e-5;
  spec.min_steps = 20000;
  spec.check_every = 2000;
  spec.max_steps = 400000;
  const auto start = std::chrono::steady_clock::now();
  const SettleResult r = settle(*sim, spec, [&](const SettleResult& now) {
    if (!log) return true;
    char buf[200];
    std::snprintf(buf, sizeof buf, "bed: settling, step %llu, t = %.4f s, KE/(m g dp) = %.3g, %.0f s",
                  static_cast<unsigned long long>(now.steps), sim->time(), now.ke_ratio,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    log(buf);
    return true;
  });
  if (!r.settled) throw SettleError("bed: did not settle within the step limit");
  fs::create_directories(cache_dir);
  saveCheckpoint(*sim, path.string());
  return sim;
}

std::unique_ptr<Simulation> makeOrificeBox(ThreadPool& pool, double hole_diameter_m) {
  SimulationConfig c = benchConfig();
  c.walls.clear();
  c.box.lo_m.z() = -3e-3;
  auto sim = std::make_unique<Simulation>(c, pool);
  auto plate = std::make_shared<frame::Frame>();
  plate->lo_m = c.box.lo_m;
  plate->hi_m = c.box.hi_m;
  plate->periodic_y = true;  // a plate has no struts to wrap
  plate->plates = {{Vec3(3e-3, 1.5e-3, 0.0), hole_diameter_m, 0.1e-3}};
  sim->setFrame(plate, 0);
  return sim;
}

std::unique_ptr<Simulation> makeOrificeStart(ThreadPool& pool, const std::string& cache_dir,
                                             const std::function<void(const std::string&)>& log) {
  const auto bed = makeBedStart(pool, cache_dir, log);
  auto sim = makeOrificeBox(pool, 8.0 * kBenchDiameter_m);
  const ParticleStore& p = bed->particles();
  for (ParticleIndex i = 0; i < p.size(); ++i)
    sim->addParticle(p.position(i), p.velocity(i), p.omega(i), p.radius[i], p.material[i]);
  return sim;
}

BenchResult timeSteps(Simulation& sim, const std::string& case_name, std::uint64_t steps,
                      std::optional<double> remove_below_m) {
  sim.prepare();
  const PhaseTimes before = sim.phaseTimes();
  const std::uint64_t rebuilds_before = sim.rebuildCount();
  double particle_steps = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  if (!remove_below_m) {
    sim.run(steps);
    particle_steps = static_cast<double>(sim.particles().size()) * static_cast<double>(steps);
  } else {
    for (std::uint64_t done = 0; done < steps;) {
      const std::uint64_t chunk = std::min<std::uint64_t>(100, steps - done);
      sim.run(chunk);
      particle_steps += static_cast<double>(sim.particles().size()) * static_cast<double>(chunk);
      done += chunk;
      std::vector<char> gone(sim.particles().size(), 0);
      bool any = false;
      for (std::size_t i = 0; i < gone.size(); ++i) any |= (gone[i] = sim.particles().z[i] < *remove_below_m) != 0;
      if (any) sim.removeParticles(gone);
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  BenchResult r;
  r.case_name = case_name;
  r.particles = sim.particles().size();
  r.steps = steps;
  r.threads = 0;
  r.dt_s = sim.dt();
  r.wall_s = wall;
  r.particle_steps_per_second = particle_steps / wall;
  const PhaseTimes& after = sim.phaseTimes();
  r.phases = {after.neighbour_s - before.neighbour_s, after.force_s - before.force_s,
              after.integrate_s - before.integrate_s};
  r.rebuilds = sim.rebuildCount() - rebuilds_before;
  r.pairs = sim.neighbourList().pairCount();
  r.crossing_pairs = sim.crossingPairCount();
  return r;
}

std::string defaultCacheDir() {
  if (const char* c = std::getenv("POREFLOW_CACHE"); c && *c) return c;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/poreflow";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/poreflow";
  return ".poreflow-cache";
}

}  // namespace poreflow::engine
