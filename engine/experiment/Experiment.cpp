#include "engine/experiment/Experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>

#include "engine/Checkpoint.hpp"
#include "engine/Error.hpp"
#include "engine/Fnv1a.hpp"
#include "engine/Insertion.hpp"
#include "engine/ThreadPool.hpp"
#include "engine/TimeStep.hpp"
#include "engine/experiment/ClogStatistics.hpp"
#include "engine/experiment/Measurements.hpp"
#include "engine/experiment/ResultDocument.hpp"
#include "engine/frame/FrameVolume.hpp"
#include "engine/frame/VoronoiFrame.hpp"

namespace poreflow::engine::experiment {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

const char* poreflowVersion() { return "0.4.0"; }

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.81;
/// The settled bed's packing fraction, to size the fill (the paper's bed: 0.575).
constexpr double kBedPhi = 0.58;
/// Random insertion stays easy up to phi ~ 0.3 (RSA jams at 0.38); the fill region is sized
/// for 0.25 above the frame.
constexpr double kFillPhi = 0.25;
/// Settled: mean KE below this fraction of m g dp, as the benchmark's bed (BenchCases.cpp): a
/// bed held by rolling friction creeps on for long below it, with no effect on the release.
constexpr double kSettleKeRatio = 1e-5;
/// Exits are looked for every kObserveEvery steps (crossing times interpolated within), spheres
/// below the removal plane re-inserted and the near-outlet region sampled every kSampleEvery.
constexpr std::uint64_t kObserveEvery = 10;
constexpr std::uint64_t kSampleEvery = 100;
/// "open": the plate leaves at this speed, faster than any grain that falls the few mm to the
/// removal plane (free fall reaches 10 m/s only after 5 m), so nothing touches it again.
constexpr double kOpenPlateSpeed_m_per_s = 10.0;
constexpr char kMagic[8] = {'P', 'F', 'J', 'O', 'B', '\0', '\0', '\n'};

struct Setup {
  std::shared_ptr<frame::Frame> frame;  ///< the frame, or the orifice plate as a frame
  json frame_info;
  double D_m = 0.0, dp_m = 0.0;
  double frame_volume_m3 = 0.0;
  std::size_t particles = 0;
  FrameFillSpec fill;
  double z_fill_m = 0.0, z_remove_m = 0.0;
  SimulationConfig config;
};

Material particleMaterial(const JobSpec& s) {
  Material m;
  m.name = "particles";
  m.youngs_modulus_Pa = s.E_Pa;
  m.poisson_ratio = s.nu;
  m.density_kg_m3 = s.rho_p_kg_m3;
  m.restitution = s.e;
  m.sliding_friction = s.mu_s;
  m.rolling_friction = s.mu_r;
  m.validate();
  return m;
}

Setup buildSetup(const JobSpec& s) {
  Setup u;
  frame::FrameSpec fs;
  fs.box_m = Vec3(s.Lx_m, s.Ly_m, s.Lz_m);
  fs.spacing_x_m = fs.spacing_y_m = fs.spacing_z_m = s.spacing_m;
  fs.mean_section_m2 = s.strut_section_m2;
  fs.mid_to_end_area_ratio = s.strut_taper;
  fs.seed = s.frame_seed;
  fs.periodic_y = true;  // the box is periodic in y
  try {
    fs.validate();
  } catch (const InputError& e) {
    throw InputError(std::string("job spec: the frame: ") + e.what());
  }
  // D comes from the frame built, in both geometries: the orifice job at a given D/dp has the
  // same spheres as the frame job it is compared with.
  auto built = std::make_shared<frame::Frame>(frame::buildVoronoiFrame(fs));
  const frame::FrameVolumes vol = frame::measureFrameVolumes(*built, 2000000);
  u.D_m = vol.pore_size_m;
  u.dp_m = u.D_m / s.D_over_dp;
  u.frame_info = {{"cells", vol.cells},
                  {"struts", built->strutCount()},
                  {"strut_length_mm", 1e3 * built->totalStrutLength_m()},
                  {"V_F_mm3", 1e9 * vol.frame_m3},
                  {"V_F_stderr_mm3", 1e9 * vol.frame_stderr_m3},
                  {"D_mm", 1e3 * u.D_m},
                  {"mean_Vp_mm3", 1e9 * vol.mean_pore_m3}};
  const double r = 0.5 * u.dp_m;
  const double V_p = 4.0 / 3.0 * kPi * r * r * r;
  if (s.geometry == Geometry::Frame) {
    u.frame = built;
    u.frame_volume_m3 = vol.frame_m3;
  } else {
    // The plate's bottom face at z = 0 (the outlet plane), its top at one third of dp.
    const double t = u.dp_m / 3.0;
    u.frame = std::make_shared<frame::Frame>();
    u.frame->lo_m = Vec3(0, 0, 0);
    u.frame->hi_m = Vec3(s.Lx_m, s.Ly_m, t);
    u.frame->periodic_y = true;
    u.frame->plates = {{Vec3(0.5 * s.Lx_m, 0.5 * s.Ly_m, t), s.Do_over_dp * u.dp_m, t}};
    u.frame_info["orifice"] = {{"Do_mm", 1e3 * s.Do_over_dp * u.dp_m}, {"thickness_mm", 1e3 * t}};
  }
  const double area = s.Lx_m * s.Ly_m;
  const double bed_volume = area * (s.Lz_m + s.bed_height_m) - u.frame_volume_m3;
  u.particles = static_cast<std::size_t>(std::llround(kBedPhi * bed_volume / V_p));
  if (u.particles > 5000000)
    throw InputError("job spec: " + std::to_string(u.particles) +
                     " spheres (D_over_dp, box and bed_height_mm together) is beyond what one job can run");
  u.fill.count = u.particles;
  u.fill.radius_m = r;
  u.fill.frame_top_m = s.geometry == Geometry::Frame ? s.Lz_m : 0.0;
  u.fill.frame_pore_volume_m3 = area * s.Lz_m - u.frame_volume_m3;
  u.fill.frame_phi = kBedPhi;
  u.fill.loose_phi = kFillPhi;
  // A sphere drops through a pore (one lattice spacing) in sqrt(2 a / g).
  u.fill.round_settle_steps = 0;  // set once dt is known, below
  // The box is sized as if the frame took none (it takes what its pores hold by rounds).
  u.z_fill_m = frameFillTop(u.fill, 0, area);
  // Open: spheres are removed 3 dp below the outlet and re-inserted on top. With a plate speed the
  // exited spheres ride the plate down and hold the column above them, so they stay: the removal
  // plane lies below the plate's last position, and the exits themselves are re-inserted on top.
  u.z_remove_m = -3.0 * u.dp_m - (s.U0_m_per_s ? *s.U0_m_per_s * s.t_max_s : 0.0);

  SimulationConfig& c = u.config;
  c.materials = {particleMaterial(s)};
  c.box.lo_m = Vec3(0.0, 0.0, u.z_remove_m - 3.0 * u.dp_m);
  c.box.hi_m = Vec3(s.Lx_m, s.Ly_m, u.z_fill_m + 4.0 * u.dp_m);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Open};
  Wall plate;
  plate.name = "plate";
  plate.point_m = Vec3::Zero();
  plate.normal = Vec3::UnitZ();
  c.walls = {plate};
  c.dt_s = s.dt_fraction * rayleighTime(r, c.materials[0]);
  u.fill.round_settle_steps = static_cast<std::uint64_t>(std::sqrt(2.0 * s.spacing_m / kG) / c.dt_s);
  c.skin_m = 0.1 * u.dp_m;
  c.seed = s.packing_seed;
  c.validate();
  return u;
}

std::size_t plateWall(const Simulation& sim) {
  for (std::size_t k = 0; k < sim.walls().size(); ++k)
    if (sim.walls()[k].name == "plate") return k;
  throw CheckpointError("job checkpoint: the simulation has no plate");
}

double keRatio(const Simulation& sim, double dp_m) {
  const ParticleStore& p = sim.particles();
  if (p.size() == 0) return 0.0;
  double mgd = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) mgd += p.mass[i] * kG * dp_m;
  return sim.kineticEnergy() / mgd;
}

// --- the job checkpoint: magic, u64 length + JSON state, u64 length + engine checkpoint, u64 FNV-1a
void putU64(std::string& out, std::uint64_t v) {
  for (int k = 0; k < 8; ++k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
std::uint64_t getU64(const std::string& in, std::size_t at) {
  std::uint64_t v = 0;
  for (int k = 0; k < 8; ++k) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[at + k])) << (8 * k);
  return v;
}
std::uint64_t fnv1a(const std::string& s, std::size_t n) { return fnv1a64(std::string_view(s.data(), n)); }

std::string packCheckpoint(const json& state, const Simulation& sim) {
  const std::string text = state.dump();
  const std::string engine = checkpointBytes(sim);
  std::string out(kMagic, sizeof kMagic);
  putU64(out, text.size());
  out += text;
  putU64(out, engine.size());
  out += engine;
  putU64(out, fnv1a(out, out.size()));
  return out;
}

struct Unpacked {
  json state;
  std::string engine;
};

Unpacked unpackCheckpoint(const std::string& bytes) {
  if (bytes.size() < sizeof kMagic + 24 || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw CheckpointError("job checkpoint: not a poreflow job checkpoint (bad magic or too short)");
  if (getU64(bytes, bytes.size() - 8) != fnv1a(bytes, bytes.size() - 8))
    throw CheckpointError("job checkpoint: checksum mismatch (the file is damaged or truncated)");
  std::size_t at = sizeof kMagic;
  const std::uint64_t n_text = getU64(bytes, at);
  at += 8;
  if (n_text > bytes.size() - at - 16) throw CheckpointError("job checkpoint: inconsistent lengths");
  Unpacked u;
  try {
    u.state = json::parse(bytes.substr(at, n_text));
  } catch (const json::exception& e) {
    throw CheckpointError(std::string("job checkpoint: bad state: ") + e.what());
  }
  at += n_text;
  const std::uint64_t n_engine = getU64(bytes, at);
  at += 8;
  if (n_engine != bytes.size() - at - 8) throw CheckpointError("job checkpoint: inconsistent lengths");
  u.engine = bytes.substr(at, n_engine);
  return u;
}

/// Clogs so far, for progress and the target: gaps above t_c (given, or the automatic one).
std::uint64_t clogsSoFar(const std::vector<double>& t, const std::optional<double>& t_c) {
  if (t.size() < 2) return 0;
  std::optional<double> tc = t_c;
  if (!tc) tc = automaticClogThreshold(t);
  if (!tc) return 0;
  std::uint64_t n = 0;
  for (std::size_t k = 1; k < t.size(); ++k) n += t[k] - t[k - 1] > *tc;
  return n;
}

}  // namespace

JobPlan planJob(const JobSpec& spec) {
  const Setup u = buildSetup(spec);
  JobPlan p;
  p.frame = u.frame_info;
  p.D_m = u.D_m;
  p.dp_m = u.dp_m;
  p.dt_s = u.config.dt_s;
  p.particles = u.particles;
  p.box_height_m = u.config.box.hi_m.z() - u.config.box.lo_m.z();
  p.steps_per_simulated_s = 1.0 / u.config.dt_s;
  return p;
}

JobRun runJob(const JobSpec& spec, const JobHooks& hooks, const std::optional<std::string>& resume) {
  const auto wall_start = Clock::now();
  auto progress = [&](JobProgress p) {
    if (hooks.progress) hooks.progress(p);
  };
  auto cancelled = [&] { return hooks.cancel && hooks.cancel->load(std::memory_order_relaxed); };

  progress({.phase = "frame"});
  Setup u = buildSetup(spec);
  ThreadPool pool(spec.threads);

  // What a checkpoint carries besides the engine's state.
  std::string phase = "settling";
  std::uint64_t phase_steps = 0;   ///< steps taken in the current phase
  double wall_before_s = 0.0;      ///< wall time of earlier sessions
  double particle_steps = 0.0;
  std::uint64_t settle_steps = 0;
  double fill_top_m = u.z_fill_m;  ///< top of the spheres inserted above the frame
  Measurements m;
  std::unique_ptr<Simulation> sim;

  if (resume) {
    Unpacked up = unpackCheckpoint(*resume);
    const json& st = up.state;
    if (st.value("spec_hash", "") != spec.hash)
      throw InputError("job checkpoint: it belongs to another job (spec hash " + st.value("spec_hash", "?") +
                       ", this spec " + spec.hash + ")");
    sim = restoreFromBytes(up.engine, pool, "job checkpoint");
    phase = st.at("phase");
    phase_steps = st.at("phase_steps");
    wall_before_s = st.at("wall_s");
    particle_steps = st.at("particle_steps");
    settle_steps = st.at("settle_steps");
    fill_top_m = st.at("fill_top_m");
    m = Measurements::fromJson(st.at("measurements"));
  } else {
    sim = std::make_unique<Simulation>(u.config, pool);
    sim->setFrame(u.frame, 0);
    progress({.phase = "filling"});
    u.fill.stop = cancelled;
    const FrameFillResult filled = fillFrameThenAbove(*sim, u.fill);
    if (filled.stopped) return {};
    fill_top_m = filled.top_m;
    particle_steps += filled.particle_steps;
  }

  auto state = [&]() {
    const double wall = wall_before_s + std::chrono::duration<double>(Clock::now() - wall_start).count();
    return json{{"version", poreflowVersion()}, {"spec_hash", spec.hash}, {"spec", spec.canonical},
                {"phase", phase}, {"phase_steps", phase_steps}, {"wall_s", wall},
                {"particle_steps", particle_steps}, {"settle_steps", settle_steps}, {"fill_top_m", fill_top_m},
                {"measurements", m.toJson()}};
  };
  auto checkpoint = [&] {
    if (hooks.checkpoint) hooks.checkpoint(packCheckpoint(state(), *sim));
  };
  auto stoppedWithCheckpoint = [] {
    JobRun stopped;
    stopped.checkpointed = true;
    return stopped;
  };
  auto last_checkpoint = Clock::now();
  auto last_progress = Clock::now() - std::chrono::hours(1);
  auto rate = [&] {
    const double wall = wall_before_s + std::chrono::duration<double>(Clock::now() - wall_start).count();
    return wall > 0 ? particle_steps / wall : 0.0;
  };
  auto due = [](Clock::time_point& last, double every_s) {
    if (std::chrono::duration<double>(Clock::now() - last).count() < every_s) return false;
    last = Clock::now();
    return true;
  };
  const double dt = sim->dt();

  // --- settle --------------------------------------------------------------------------------
  if (phase == "settling") {
    const double t_fall = std::sqrt(2.0 * fill_top_m / kG);
    const auto min_steps = static_cast<std::uint64_t>(1.2 * t_fall / dt);
    const auto max_steps = min_steps + static_cast<std::uint64_t>(3.0 / dt);
    const std::uint64_t check_every = 1000;
    for (;;) {
      if (cancelled()) {
        checkpoint();
        return stoppedWithCheckpoint();
      }
      sim->run(check_every);
      phase_steps += check_every;
      particle_steps += static_cast<double>(sim->particles().size() * check_every);
      const double ke = keRatio(*sim, u.dp_m);
      if (due(last_progress, hooks.progress_every_s))
        progress({.phase = "settling", .sim_time_s = sim->time(), .particles = sim->particles().size(),
                  .particle_steps_per_s = rate(), .ke_ratio = ke});
      if (phase_steps >= min_steps && ke < kSettleKeRatio) break;
      if (phase_steps >= max_steps)
        throw BlowUpError("the bed did not settle within " + std::to_string(max_steps) +
                          " steps (mean KE " + std::to_string(ke) + " m g dp)");
      if (due(last_checkpoint, spec.checkpoint_every_s)) checkpoint();
    }
    // Release.
    settle_steps = phase_steps;
    phase = "flowing";
    phase_steps = 0;
    m.release_time_s = sim->time();
    for (double z : sim->particles().z) m.bed_top_m = std::max(m.bed_top_m, z);
    const double U0 = spec.U0_m_per_s.value_or(kOpenPlateSpeed_m_per_s);
    sim->setWallVelocity(plateWall(*sim), Vec3(0.0, 0.0, -U0));
    checkpoint();
    last_checkpoint = Clock::now();
  }

  // --- flow ----------------------------------------------------------------------------------
  const std::size_t plate = plateWall(*sim);
  const double slab_m = 2.0 * u.D_m;  // the paper's near-outlet region: within 2D above the outlet
  const double bed_lo = spec.Lz_m + 2.0 * u.dp_m;
  const double bed_hi = spec.Lz_m + spec.bed_height_m - 2.0 * u.dp_m;
  std::vector<double> z_before(sim->particles().z.begin(), sim->particles().z.end());
  std::string ended_by = "t_max";
  bool arrested = false;
  std::uint64_t clogs_now = clogsSoFar(m.exit_times_s, spec.t_c_s);
  // The clog count (for progress and the target) is taken every 1% of the window, on a grid of
  // steps, so that a resumed job stops where an unbroken one does.
  // The ETA from this session's flowing rate alone (the fill and the settling were slower).
  const auto flow_wall_start = Clock::now();
  const double flow_t_start = sim->time() - m.release_time_s;
  const std::uint64_t count_every = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(0.01 * spec.t_max_s / (static_cast<double>(kSampleEvery) * dt)));
  for (;;) {
    const double t = sim->time() - m.release_time_s;
    if (t >= spec.t_max_s - 0.5 * dt) break;
    if (cancelled()) {
      checkpoint();
      return stoppedWithCheckpoint();
    }
    const double t_before = sim->time();
    sim->run(kObserveEvery);
    phase_steps += kObserveEvery;
    particle_steps += static_cast<double>(sim->particles().size() * kObserveEvery);
    recordExits(*sim, z_before, t_before, m);
    if (phase_steps % kSampleEvery == 0) {
      // Re-insert on top of the bed what fell past the removal plane: same count, same size.
      const ParticleStore& p = sim->particles();
      std::vector<char> gone(p.size(), 0);
      std::size_t n_gone = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        gone[i] = p.z[i] < u.z_remove_m;
        n_gone += gone[i];
      }
      if (n_gone > 0) sim->removeParticles(gone);
      std::uint64_t want = n_gone + m.pending_reinsert;
      if (spec.U0_m_per_s) {  // plate-controlled: as many as exited, to keep the bed's height
        want += m.exit_times_s.size() - m.exits_reinserted;
        m.exits_reinserted = m.exit_times_s.size();
      }
      if (want > 0) {
        const double r = 0.5 * u.dp_m;
        // At least 4 dp deep: the spheres of the last batches, inserted at rest, are still
        // falling through it (2 dp left 5% of the spheres pending at D/dp 5, U0 0.01 m/s).
        const double layer = std::max(8.0 * r, static_cast<double>(want) * 4.0 / 3.0 * kPi * r * r * r /
                                                   (kFillPhi * spec.Lx_m * spec.Ly_m));
        InsertionSpec ins;
        ins.count = want;
        ins.radius_m = r;
        ins.allow_fewer = true;  // what finds no room waits for the next batch
        // From 2 dp above the highest sphere at the release (the spheres of earlier batches lie
        // on the bed's surface below), in a layer loose enough for random insertion; the box was
        // made tall enough.
        ins.region_lo_m = Vec3(0.0, 0.0, m.bed_top_m + 3.0 * r);
        ins.region_hi_m = Vec3(spec.Lx_m, spec.Ly_m, m.bed_top_m + 5.0 * r + layer);
        const ParticleId first = insertRandom(*sim, ins);
        const std::uint64_t placed = sim->nextId() - first;
        m.reinserted += placed;
        m.pending_reinsert = want - placed;
        z_before.assign(sim->particles().z.begin(), sim->particles().z.end());
      }
      sampleNearOutlet(*sim, slab_m, m.near_outlet);
      const std::size_t n = sim->particles().size();
      m.ke_times_s.push_back(sim->time() - m.release_time_s);
      m.ke_mean_J.push_back(n ? sim->kineticEnergy() / static_cast<double>(n) : 0.0);
      if (bed_hi > bed_lo) {
        m.bed_phi_sum += slabPackingFraction(*sim, bed_lo, bed_hi);
        ++m.bed_phi_samples;
      }
      if (spec.U0_m_per_s) {
        const double column_lo = sim->walls()[plate].point_m.z() + 1.5 * u.dp_m;
        const double column_hi = -u.dp_m;
        if (column_hi - column_lo >= u.dp_m) {
          m.plate_column_phi_sum += slabPackingFraction(*sim, column_lo, column_hi);
          ++m.plate_column_phi_samples;
        }
      }
      // Arrest: no exit for arrest_s and the bed at rest.
      const double t_now = sim->time() - m.release_time_s;
      const double last_exit = m.exit_times_s.empty() ? 0.0 : m.exit_times_s.back();
      if (t_now - last_exit > spec.arrest_s && keRatio(*sim, u.dp_m) < spec.arrest_ke_ratio) {
        arrested = true;
        ended_by = "arrest";
        break;
      }
      if ((phase_steps / kSampleEvery) % count_every == 0) {
        clogs_now = clogsSoFar(m.exit_times_s, spec.t_c_s);
        if (spec.target_clogs > 0 && clogs_now >= spec.target_clogs) {
          ended_by = "target_clogs";
          break;
        }
      }
    }
    if (due(last_progress, hooks.progress_every_s)) {
      const double t_now = sim->time() - m.release_time_s;
      const double span = std::max(0.05, 0.05 * spec.t_max_s);
      const auto from = std::lower_bound(m.exit_times_s.begin(), m.exit_times_s.end(), t_now - span);
      const double mass = sim->particles().size() ? sim->particles().mass[0] : 0.0;
      const double q = static_cast<double>(m.exit_times_s.end() - from) * mass / std::min(span, std::max(t_now, dt));
      const double flow_wall = std::chrono::duration<double>(Clock::now() - flow_wall_start).count();
      const double sim_rate = flow_wall > 0 && t_now > flow_t_start ? (t_now - flow_t_start) / flow_wall : 0.0;
      progress({.phase = "flowing", .sim_time_s = t_now, .target_s = spec.t_max_s,
                .exits = m.exit_times_s.size(), .clogs = clogs_now, .Q_kg_per_s = q,
                .particles = sim->particles().size(), .particle_steps_per_s = rate(),
                .eta_s = sim_rate > 0 ? (spec.t_max_s - t_now) / sim_rate : -1.0,
                .ke_ratio = keRatio(*sim, u.dp_m)});
    }
    if (due(last_checkpoint, spec.checkpoint_every_s)) checkpoint();
  }

  const double wall = wall_before_s + std::chrono::duration<double>(Clock::now() - wall_start).count();
  ResultInputs in;
  in.spec = &spec;
  in.measurements = &m;
  in.frame_info = u.frame_info;
  in.D_m = u.D_m;
  in.dp_m = u.dp_m;
  in.particle_mass_kg = spec.rho_p_kg_m3 * kPi * u.dp_m * u.dp_m * u.dp_m / 6.0;
  in.particles = sim->particles().size();
  in.dt_s = dt;
  in.settle_steps = settle_steps;
  in.window_s = sim->time() - m.release_time_s;
  in.ended_by = ended_by;
  in.arrested = arrested;
  in.near_outlet_height_m = slab_m;
  in.wall_s = wall;
  in.particle_steps = particle_steps;
  in.version = poreflowVersion();
  JobRun run;
  run.completed = true;
  run.result = buildResultDocument(in);
  run.series = buildSeries(in);
  progress({.phase = "done", .sim_time_s = in.window_s, .target_s = spec.t_max_s,
            .exits = m.exit_times_s.size(), .clogs = run.result["clogs"]["n_clogs"].get<std::uint64_t>(),
            .Q_kg_per_s = run.result["flow_rate"]["Q_mean_kg_per_s"].get<double>(),  // the window's mean
            .particles = in.particles, .particle_steps_per_s = rate(), .eta_s = 0.0});
  return run;
}

}  // namespace poreflow::engine::experiment
