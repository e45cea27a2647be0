#include "engine/experiment/JobRunner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/experiment/ResultDocument.hpp"
#include "engine/frame/FrameMesh.hpp"
#include "engine/io/VtkWriter.hpp"
#include "engine/stats/ClogStatistics.hpp"

namespace poreflow::engine::experiment {

using json = nlohmann::json;

namespace {

/// Settled: mean KE below this fraction of m g dp, as the benchmark's bed (BenchCases.cpp): a
/// bed held by rolling friction creeps on for long below it, with no effect on the release.
constexpr double kSettleKeRatio = 1e-5;
constexpr std::uint64_t kSettleCheckEvery = 1000;
/// Exits are looked for every kObserveEvery steps (crossing times interpolated within), spheres
/// below the removal plane re-inserted and the near-outlet region sampled every kSampleEvery.
constexpr std::uint64_t kObserveEvery = 10;
constexpr std::uint64_t kSampleEvery = 100;
/// "open": the plate leaves at this speed, faster than any grain that falls the few mm to the
/// removal plane (free fall reaches 10 m/s only after 5 m), so nothing touches it again.
constexpr double kOpenPlateSpeed_m_per_s = 10.0;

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

JobRunner::JobRunner(const JobSpec& spec, const RunOptions& options, const JobHooks& hooks)
    : m_spec(spec),
      m_options(options),
      m_hooks(hooks),
      m_setup(buildSetup(spec)),
      m_pool(options.threads),
      m_wall_start(Clock::now()),
      m_last_checkpoint(Clock::now()),
      m_last_progress(Clock::now() - std::chrono::hours(1)) {}

JobRun JobRunner::run(const std::optional<std::string>& resume) {
  // A resumed job reports from its restored state on: a frame phase at 0 would set the daemon's
  // progress back for as long as a paper-scale restore takes.
  if (!resume) report({.phase = JobPhase::Frame});
  bool settled = false;
  if (resume) {
    restore(*resume);
  } else if (!(settled = reuseFill())) {
    m_sim = std::make_unique<Simulation>(m_setup.config, m_pool);
    m_sim->setFrame(m_setup.frame, 0);
    m_state.phase = JobPhase::Filling;
  }
  // A growth stopped between increments checkpoints and goes on from there; the rounds have
  // nothing to keep (a half-poured box) and start over.
  if (m_state.phase == JobPhase::Filling && !fill()) return m_spec.fill == FillMethod::Growth ? stopped() : JobRun{};
  if (!m_options.vtk_dir.empty() && m_options.vtk_every_s > 0.0) {
    const std::string frame_vtk = m_options.vtk_dir + "/frame.vtk";
    if (!std::filesystem::exists(frame_vtk)) frame::writeVtk(frame::frameSurface(*m_setup.frame), frame_vtk);
    // Snapshot k is of simulated time k * vtk_every_s (from the fill's start), so a resumed run
    // goes on with the numbers the unbroken run would have used.
    m_vtk_written = static_cast<std::uint64_t>(std::floor(m_sim->time() / m_options.vtk_every_s)) + 1;
  }
  if (m_state.phase == JobPhase::Settling) {
    if (!settled) {
      if (!settle()) return stopped();
      keepFill();
    }
    release();
  }
  if (m_state.phase == JobPhase::Flowing && !flow()) return stopped();
  return result();
}

void JobRunner::restore(const std::string& bytes) {
  JobCheckpoint c = unpackJobCheckpoint(bytes);
  const bool extending = continuesFrom(m_spec, c);
  m_sim = restoreFromBytes(c.engine, m_pool, "job checkpoint");
  m_state = std::move(c.state);
  if (extending) {
    const double t_now = m_sim->time() - m_state.m.release_time_s;
    // A run stopped mid-window may have flowed past the new window's end: refuse it too.
    if (m_state.phase == JobPhase::Flowing && t_now > m_spec.t_max_s)
      throw InputError("job checkpoint: its run has flowed " + std::to_string(t_now) +
                       " s, past this window's t_max_s; a window can be extended, not shortened");
    if (m_state.phase == JobPhase::Done) {
      m_state.extended_from = {{"spec_hash", c.spec_hash}, {"t_end_s", t_now}};
      m_state.phase = JobPhase::Flowing;
    }
    m_state.ended_by.clear();
  }
  m_have_checkpoint = true;
}

bool JobRunner::reuseFill() {
  if (!m_hooks.fills.find) return false;
  const std::string& hash = m_spec.fill_hash;
  try {
    const std::optional<std::string> bytes = m_hooks.fills.find(hash);
    if (!bytes) return false;
    JobCheckpoint c = unpackJobCheckpoint(*bytes, "kept fill " + hash);
    // Matched on the inputs themselves, not on a 64-bit hash that could be made to collide.
    if (c.state.phase != JobPhase::Settling || !c.state.settled_fill ||
        parseJobSpec(c.spec).fill_inputs != m_spec.fill_inputs)
      throw CheckpointError("kept fill " + hash + ": not a settled fill of this job's inputs");
    // Another engine may fill otherwise: its bed is no longer the one this job would settle.
    if (c.version != poreflowVersion() || c.engine_source != engineSourceHash())
      throw CheckpointError("kept fill " + hash + ": settled by another build (poreflow " + c.version + ", engine " +
                            c.engine_source.substr(0, 12) + "; this is " + poreflowVersion() + ", engine " +
                            std::string(engineSourceHash()).substr(0, 12) + ")");
    m_sim = restoreFromBytes(c.engine, m_pool, "kept fill " + hash);
    m_state = std::move(c.state);
    m_state.settled_fill = false;
    // This job's cost is its own: the fill's wall time and work are the settling job's.
    m_state.fill_reused = {{"fill_hash", hash}, {"spec_hash", c.spec_hash}, {"release_wall_s", m_state.wall_s}};
    m_state.wall_s = 0.0;
    m_state.particle_steps = 0.0;
    return true;
  } catch (const std::exception& e) {
    if (m_hooks.warning) m_hooks.warning(std::string("the kept fill is not used (the job fills anew): ") + e.what());
    return false;
  }
}

void JobRunner::keepFill() {
  if (!m_hooks.fills.keep) return;
  JobState s = m_state;
  s.wall_s = wallSeconds();
  s.settled_fill = true;
  try {
    m_hooks.fills.keep(m_spec.fill_hash, packJobCheckpoint(m_spec, s, *m_sim));
  } catch (const std::exception& e) {
    if (m_hooks.warning) m_hooks.warning(std::string("the settled fill is not kept: ") + e.what());
  }
}

bool JobRunner::fill() {
  const bool filled = m_spec.fill == FillMethod::Growth ? fillGrowing() : fillByRounds();
  if (!filled) return false;
  m_state.fill_steps = m_sim->stepCount();  // a job's first steps are its fill's
  m_state.phase = JobPhase::Settling;
  m_state.phase_steps = 0;
  return true;
}

bool JobRunner::fillGrowing() {
  GrowthFillSpec f = m_setup.growth;
  f.increments_done = m_state.fill_increment;
  f.stop = [this] { return cancelled(); };
  std::uint64_t counted_to = m_sim->stepCount();
  f.increment_done = [&](int k) {
    m_state.fill_increment = k;
    m_state.particle_steps += static_cast<double>(m_sim->particles().size() * (m_sim->stepCount() - counted_to));
    counted_to = m_sim->stepCount();
    const auto& radius = m_sim->particles().radius;
    report({.phase = JobPhase::Filling,
            .sim_time_s = m_sim->time(),
            .fill_method = FillMethod::Growth,
            .fill_increment = k,
            .fill_increments = f.increments,
            .fill_radius_fraction = radius.empty() ? 1.0 : radius[0] / f.radius_m,
            .particles = m_sim->particles().size(),
            .particle_steps_per_s = rate(),
            .eta_s = etaBeforeFlow(static_cast<double>(f.grow_steps) * (f.increments - k) / f.increments +
                                   plannedSettleSteps())});
    if (due(m_last_checkpoint, m_options.checkpoint_every_s)) checkpoint();
  };
  report({.phase = JobPhase::Filling,
          .fill_method = FillMethod::Growth,
          .fill_increment = m_state.fill_increment,
          .fill_increments = f.increments});
  const GrowthFillResult filled = fillByGrowth(*m_sim, f);
  m_state.fill_top_m = filled.top_m;
  return !filled.stopped;
}

bool JobRunner::fillByRounds() {
  FrameFillSpec f = m_setup.rounds;
  const std::size_t in_frame_at_most = frameFillCount(f);
  f.stop = [this] { return cancelled(); };
  f.round_done = [&](int round, std::size_t placed) {
    report({.phase = JobPhase::Filling,
            .sim_time_s = m_sim->time(),
            .fill_round = round,
            .fill_placed = placed,
            .fill_target = in_frame_at_most,
            .particles = m_sim->particles().size(),
            .particle_steps_per_s = rate()});
  };
  report({.phase = JobPhase::Filling, .fill_target = in_frame_at_most});
  const FrameFillResult filled = fillFrameThenAbove(*m_sim, f);
  m_state.particle_steps += filled.particle_steps;
  m_state.fill_top_m = filled.top_m;
  return !filled.stopped;
}

bool JobRunner::settle() {
  const double dt = m_sim->dt();
  SettleSpec s;
  s.ke_ratio = kSettleKeRatio;
  // Settled no sooner than the top spheres could have dropped onto the bed: from the top of the
  // loose region the rounds pour from, or across the gap the growth leaves above the settled
  // height.
  const double drop_m = m_spec.fill == FillMethod::Growth ? growthDrop_m(m_state.fill_top_m) : m_state.fill_top_m;
  const double t_fall = std::sqrt(2.0 * drop_m / kG_m_per_s2);
  s.min_steps = static_cast<std::uint64_t>(1.2 * t_fall / dt);
  s.max_steps = s.min_steps + static_cast<std::uint64_t>(3.0 / dt);
  s.check_every = kSettleCheckEvery;
  s.steps_done = m_state.phase_steps;
  m_settle_prev_steps = 0;
  const SettleResult r = engine::settle(*m_sim, s, [&](const SettleResult& now) { return settleCheck(s, now); });
  if (r.stopped) return false;
  if (!r.settled)
    throw SettleError("the bed did not settle within " + std::to_string(s.max_steps) + " steps (mean KE " +
                      std::to_string(r.ke_ratio) + " m g dp, threshold " + std::to_string(s.ke_ratio) + ")");
  return true;
}

bool JobRunner::settleCheck(const SettleSpec& s, const SettleResult& now) {
  m_state.phase_steps = now.steps;
  m_state.particle_steps += static_cast<double>(m_sim->particles().size() * s.check_every);
  // The estimate: the steps still owed to min_steps or to the planned creep, or the KE's
  // log-decay extrapolated (which reads 0 whenever the creep's KE rises for a while).
  double steps_left = std::max(static_cast<double>(s.min_steps > now.steps ? s.min_steps - now.steps : 0),
                               plannedSettleSteps() - static_cast<double>(now.steps));
  if (m_settle_prev_steps > 0 && now.ke_ratio < m_settle_prev_ke && now.ke_ratio > s.ke_ratio) {
    const double per_step =
        std::log(m_settle_prev_ke / now.ke_ratio) / static_cast<double>(now.steps - m_settle_prev_steps);
    steps_left = std::max(steps_left, std::log(now.ke_ratio / s.ke_ratio) / per_step);
  }
  m_settle_prev_steps = now.steps;
  m_settle_prev_ke = now.ke_ratio;
  report({.phase = JobPhase::Settling,
          .sim_time_s = m_sim->time(),
          .ke_ratio = now.ke_ratio,
          .ke_target = s.ke_ratio,
          .particles = m_sim->particles().size(),
          .particle_steps_per_s = rate(),
          .eta_s = etaBeforeFlow(steps_left)});
  snapshotIfDue();
  if (cancelled()) return false;
  if (due(m_last_checkpoint, m_options.checkpoint_every_s)) checkpoint();
  return true;
}

void JobRunner::release() {
  m_state.settle_steps = m_state.phase_steps;
  m_state.release_wall_s = wallSeconds();
  const double dp = m_setup.dp_m;
  if (m_spec.bed_height_m > 4.0 * dp)  // the bed's bulk, 2 dp clear of the frame and of the top
    m_state.release_bed_phi =
        slabPackingFraction(*m_sim, m_spec.Lz_m + 2.0 * dp, m_spec.Lz_m + m_spec.bed_height_m - 2.0 * dp);
  if (m_setup.growth.frame_pore_volume_m3 > 0)  // the slab's sphere volume over the pores' volume
    m_state.release_pore_phi = slabPackingFraction(*m_sim, 0.0, m_spec.Lz_m) * m_spec.Lx_m * m_spec.Ly_m * m_spec.Lz_m /
                               m_setup.growth.frame_pore_volume_m3;
  m_state.phase = JobPhase::Flowing;
  m_state.phase_steps = 0;
  Measurements& m = m_state.m;
  m.release_time_s = m_sim->time();
  for (double z : m_sim->particles().z) m.bed_top_m = std::max(m.bed_top_m, z);
  const double U0 = m_spec.U0_m_per_s.value_or(kOpenPlateSpeed_m_per_s);
  m_sim->setWallVelocity(m_sim->configWall(m_setup.plate_wall), Vec3(0.0, 0.0, -U0));
  m_sim->setModelSwitches(m_spec.model);
  if (m_hooks.released) m_hooks.released(*m_sim);
  checkpoint();
  m_last_checkpoint = Clock::now();
}

bool JobRunner::flow() {
  const double dt = m_sim->dt();
  const Measurements& m = m_state.m;
  m_z_before.assign(m_sim->particles().z.begin(), m_sim->particles().z.end());
  m_state.ended_by = "t_max";
  m_state.clogs_reported = std::max(m_state.clogs_reported, clogsSoFar(m.exit_times_s, m_spec.t_c_s));
  // The clog count (for progress and the target) is taken every 1% of the window, on a grid of
  // steps, so that a resumed job stops where an unbroken one does.
  m_count_every = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(0.01 * m_spec.t_max_s / (static_cast<double>(kSampleEvery) * dt)));
  // The ETA from this session's flowing rate alone (the fill and the settling were slower).
  m_flow_wall_start = Clock::now();
  m_flow_t_start = m_sim->time() - m.release_time_s;
  for (;;) {
    if (m_sim->time() - m.release_time_s >= m_spec.t_max_s - 0.5 * dt) break;
    if (cancelled()) return false;
    flowStep();
    if (m_state.phase_steps % kSampleEvery == 0) {
      reinsert();
      sample();
      if (endsAtSample()) break;
    }
    snapshotIfDue();
    if (m_reported_phase != JobPhase::Flowing || due(m_last_progress, m_options.progress_every_s)) reportFlow();
    if (due(m_last_checkpoint, m_options.checkpoint_every_s)) checkpoint();
  }
  return true;
}

void JobRunner::flowStep() {
  const double t_before = m_sim->time();
  m_sim->run(kObserveEvery);
  m_state.phase_steps += kObserveEvery;
  m_state.particle_steps += static_cast<double>(m_sim->particles().size() * kObserveEvery);
  recordExits(*m_sim, m_z_before, t_before, m_state.m);
}

void JobRunner::reinsert() {
  Measurements& m = m_state.m;
  // Re-insert on top of the bed what fell past the removal plane: same count, same size (unless
  // the job lets the bed drain).
  const ParticleStore& p = m_sim->particles();
  std::vector<char> gone(p.size(), 0);
  std::size_t n_gone = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    gone[i] = p.z[i] < m_setup.z_remove_m;
    n_gone += gone[i];
  }
  if (n_gone > 0) m_sim->removeParticles(gone);
  if (!m_spec.reinsert) {  // the bed drains
    if (n_gone > 0) m_z_before.assign(m_sim->particles().z.begin(), m_sim->particles().z.end());
    return;
  }
  std::uint64_t want = n_gone + m.pending_reinsert;
  if (m_spec.U0_m_per_s) {  // plate-controlled: as many as exited, to keep the bed's height
    want += m.exit_times_s.size() - m.exits_reinserted;
    m.exits_reinserted = m.exit_times_s.size();
  }
  if (want == 0) return;
  const double r = 0.5 * m_setup.dp_m;
  // At least 4 dp deep: the spheres of the last batches, inserted at rest, are still falling
  // through it, and a thinner layer left spheres pending (docs/experiment.md, protocol step 4).
  const double layer =
      std::max(8.0 * r, static_cast<double>(want) * sphereVolume(r) / (kFillPhi * m_spec.Lx_m * m_spec.Ly_m));
  InsertionSpec ins;
  ins.count = want;
  ins.radius_m = r;
  ins.allow_fewer = true;  // what finds no room waits for the next batch
  // From 2 dp above the highest sphere at the release (the spheres of earlier batches lie on the
  // bed's surface below), in a layer loose enough for random insertion; the box was made tall
  // enough.
  ins.region_lo_m = Vec3(0.0, 0.0, m.bed_top_m + 3.0 * r);
  ins.region_hi_m = Vec3(m_spec.Lx_m, m_spec.Ly_m, m.bed_top_m + 5.0 * r + layer);
  const ParticleId first = insertRandom(*m_sim, ins);
  const std::uint64_t placed = m_sim->nextId() - first;
  m.reinserted += placed;
  m.pending_reinsert = want - placed;
  m_z_before.assign(m_sim->particles().z.begin(), m_sim->particles().z.end());
}

void JobRunner::sample() {
  Measurements& m = m_state.m;
  const double dp = m_setup.dp_m;
  sampleNearOutlet(*m_sim, 2.0 * m_setup.D_m, m.near_outlet);  // the paper's 2D above the outlet
  const std::size_t n = m_sim->particles().size();
  m.ke_times_s.push_back(m_sim->time() - m.release_time_s);
  m.ke_mean_J.push_back(n ? m_sim->kineticEnergy() / static_cast<double>(n) : 0.0);
  const double bed_lo = m_spec.Lz_m + 2.0 * dp;
  const double bed_hi = m_spec.Lz_m + m_spec.bed_height_m - 2.0 * dp;
  if (bed_hi > bed_lo) {
    m.bed_phi_sum += slabPackingFraction(*m_sim, bed_lo, bed_hi);
    ++m.bed_phi_samples;
  }
  if (m_spec.U0_m_per_s) {
    const double column_lo = m_sim->walls()[m_sim->configWall(m_setup.plate_wall)].point_m.z() + 1.5 * dp;
    const double column_hi = -dp;
    if (column_hi - column_lo >= dp) {
      m.plate_column_phi_sum += slabPackingFraction(*m_sim, column_lo, column_hi);
      ++m.plate_column_phi_samples;
    }
  }
}

bool JobRunner::endsAtSample() {
  const Measurements& m = m_state.m;
  // Arrest: no exit for arrest_s and the bed at rest.
  const double t_now = m_sim->time() - m.release_time_s;
  const double last_exit = m.exit_times_s.empty() ? 0.0 : m.exit_times_s.back();
  if (t_now - last_exit > m_spec.arrest_s && keRatio() < m_spec.arrest_ke_ratio) {
    m_arrested = true;
    m_state.ended_by = "arrest";
    return true;
  }
  if ((m_state.phase_steps / kSampleEvery) % m_count_every != 0) return false;
  const std::uint64_t clogs = clogsSoFar(m.exit_times_s, m_spec.t_c_s);
  m_state.clogs_reported = std::max(m_state.clogs_reported, clogs);
  if (m_spec.target_clogs > 0 && clogs >= m_spec.target_clogs) {
    m_state.ended_by = "target_clogs";
    return true;
  }
  return false;
}

JobRun JobRunner::result() {
  const Measurements& m = m_state.m;
  if (m_state.phase == JobPhase::Done) m_arrested = m_state.ended_by == "arrest";
  m_state.phase = JobPhase::Done;
  ResultInputs in;
  in.spec = &m_spec;
  in.measurements = &m;
  in.frame_info = m_setup.frame_info;
  in.D_m = m_setup.D_m;
  in.dp_m = m_setup.dp_m;
  in.particle_mass_kg = m_spec.rho_p_kg_m3 * sphereVolume(0.5 * m_setup.dp_m);
  in.particles = m_sim->particles().size();
  in.dt_s = m_sim->dt();
  in.settle_steps = m_state.settle_steps;
  if (m_state.fill_steps > 0)  // a checkpoint from before the fill was recorded has none
    in.fill = {{"method", m_spec.fill == FillMethod::Growth ? "growth" : "rounds"},
               {"fill_steps", m_state.fill_steps},
               {"settle_steps", m_state.settle_steps},
               {"steps", m_state.fill_steps + m_state.settle_steps},
               {"fill_hash", m_spec.fill_hash},
               {"bed_phi", m_state.release_bed_phi > 0 ? json(m_state.release_bed_phi) : json(nullptr)},
               {"bed_phi_paper", kPaperBedPhi},
               {"frame_pore_phi", m_state.release_pore_phi > 0 ? json(m_state.release_pore_phi) : json(nullptr)}};
  in.window_s = m_sim->time() - m.release_time_s;
  in.ended_by = m_state.ended_by;
  in.arrested = m_arrested;
  in.near_outlet_height_m = 2.0 * m_setup.D_m;
  in.wall_s = wallSeconds();
  in.release_wall_s = m_state.release_wall_s;
  in.particle_steps = m_state.particle_steps;
  in.threads = m_pool.threads();
  in.version = poreflowVersion();
  in.extended_from = m_state.extended_from;
  in.fill_reused = m_state.fill_reused;
  JobRun run;
  run.completed = true;
  if (m_flow_wall_start != Clock::time_point{}) {
    run.flow_wall_s = std::chrono::duration<double>(Clock::now() - m_flow_wall_start).count();
    run.flow_simulated_s = in.window_s - m_flow_t_start;
  }
  run.result = buildResultDocument(in);
  run.series = buildSeries(in);
  // The last state, so that a longer window can continue from it.
  checkpoint();
  report({.phase = JobPhase::Done,
          .sim_time_s = m_sim->time(),
          .flow_time_s = in.window_s,
          .target_s = m_spec.t_max_s,
          .exits = m.exit_times_s.size(),
          .clogs = run.result["clogs"]["n_clogs"].get<std::uint64_t>(),
          .Q_kg_per_s = run.result["flow_rate"]["Q_mean_kg_per_s"].get<double>(),  // the window's mean
          .Q_interval_s = in.window_s - run.result["flow_rate"]["warmup_s"].get<double>(),
          .particles = in.particles,
          .particle_steps_per_s = rate(),
          .eta_s = 0.0});
  run.checkpointed = m_have_checkpoint;
  return run;
}

bool JobRunner::cancelled() const { return m_hooks.cancel && m_hooks.cancel->load(std::memory_order_relaxed); }

void JobRunner::checkpoint() {
  if (!m_hooks.checkpoint) return;
  JobState s = m_state;
  s.wall_s = wallSeconds();
  try {
    m_hooks.checkpoint(packJobCheckpoint(m_spec, s, *m_sim));
    m_have_checkpoint = true;
  } catch (const std::exception& e) {
    if (m_hooks.warning)
      m_hooks.warning(std::string("checkpoint not written (the run goes on") +
                      (m_have_checkpoint ? ", the last good one is kept" : "") + "): " + e.what());
  }
}

JobRun JobRunner::stopped() {
  checkpoint();
  JobRun r;
  r.checkpointed = m_have_checkpoint;
  return r;
}

bool JobRunner::due(Clock::time_point& last, double every_s) const {
  if (std::chrono::duration<double>(Clock::now() - last).count() < every_s) return false;
  last = Clock::now();
  return true;
}

void JobRunner::report(const JobProgress& p) {
  if (!m_hooks.progress) return;
  // A new phase and the end at once; within a phase at the progress interval.
  if (p.phase == JobPhase::Done || p.phase != m_reported_phase || due(m_last_progress, m_options.progress_every_s)) {
    m_reported_phase = p.phase;
    m_last_progress = Clock::now();
    JobProgress q = p;
    q.particle_steps = m_state.particle_steps;
    m_hooks.progress(q);
  }
}

void JobRunner::reportFlow() {
  if (!m_hooks.progress) return;
  const Measurements& m = m_state.m;
  const double dt = m_sim->dt();
  const double t_now = m_sim->time() - m.release_time_s;
  const double span = std::min(std::max(0.05, 0.05 * m_spec.t_max_s), std::max(t_now, dt));
  const auto from = std::lower_bound(m.exit_times_s.begin(), m.exit_times_s.end(), t_now - span);
  const double mass = m_spec.rho_p_kg_m3 * sphereVolume(0.5 * m_setup.dp_m);
  const double q = static_cast<double>(m.exit_times_s.end() - from) * mass / span;
  const double flow_wall = std::chrono::duration<double>(Clock::now() - m_flow_wall_start).count();
  const double sim_rate = flow_wall > 0 && t_now > m_flow_t_start ? (t_now - m_flow_t_start) / flow_wall : 0.0;
  m_reported_phase = JobPhase::Flowing;
  m_last_progress = Clock::now();
  m_hooks.progress({.phase = JobPhase::Flowing,
                    .sim_time_s = m_sim->time(),
                    .flow_time_s = t_now,
                    .target_s = m_spec.t_max_s,
                    .ke_ratio = keRatio(),
                    .exits = m.exit_times_s.size(),
                    .clogs = m_state.clogs_reported,
                    .Q_kg_per_s = q,
                    .Q_interval_s = span,
                    .particles = m_sim->particles().size(),
                    .particle_steps_per_s = rate(),
                    .particle_steps = m_state.particle_steps,
                    .eta_s = sim_rate > 0 ? (m_spec.t_max_s - t_now) / sim_rate : -1.0});
}

void JobRunner::snapshotIfDue() {
  if (m_options.vtk_dir.empty() || m_options.vtk_every_s <= 0.0) return;
  if (m_sim->time() < static_cast<double>(m_vtk_written) * m_options.vtk_every_s) return;
  char name[64];
  std::snprintf(name, sizeof name, "/particles_%06llu.vtk", static_cast<unsigned long long>(m_vtk_written));
  try {
    writeParticlesVtk(*m_sim, m_options.vtk_dir + name);
  } catch (const std::exception& e) {
    if (m_hooks.warning) m_hooks.warning(std::string("VTK snapshot not written: ") + e.what());
  }
  m_vtk_written = static_cast<std::uint64_t>(std::floor(m_sim->time() / m_options.vtk_every_s)) + 1;
}

double JobRunner::wallSeconds() const {
  return m_state.wall_s + std::chrono::duration<double>(Clock::now() - m_wall_start).count();
}

double JobRunner::rate() const {
  const double wall = wallSeconds();
  return wall > 0 ? m_state.particle_steps / wall : 0.0;
}

double JobRunner::etaBeforeFlow(double steps_before_flow) const {
  const double r = rate();
  if (r <= 0) return -1.0;
  const double window_steps = m_spec.t_max_s / m_sim->dt();
  return (std::max(steps_before_flow, 0.0) + window_steps) * static_cast<double>(m_sim->particles().size()) / r;
}

double JobRunner::plannedSettleSteps() const { return plannedSettle_s(m_spec, m_setup.dp_m) / m_sim->dt(); }

double JobRunner::keRatio() const {
  const ParticleStore& p = m_sim->particles();
  if (p.size() == 0) return 0.0;
  double mgd = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) mgd += p.mass[i] * kG_m_per_s2 * m_setup.dp_m;
  return m_sim->kineticEnergy() / mgd;
}

}  // namespace poreflow::engine::experiment
