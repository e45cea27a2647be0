// A small real job end to end (engine/experiment/Experiment.hpp): the paper's protocol on a
// 6 x 3 x 3 mm frame (54 cells) under a 2 mm bed, D/dp = 3.5 (~2300 spheres), 0.04 s of flow.
// The result validates against schema/result.schema.json, its numbers agree with each other,
// and a run stopped and resumed (through the library, and through `poreflow run` killed with
// SIGTERM) ends with the same document as an unbroken one, an orifice job with its profile.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numeric>
#include <optional>
#include <sstream>
#include <thread>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/JobState.hpp"
#include "engine/experiment/JsonSchema.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Filled by rounds, as when the bands below were measured (docs/validation.md): the growth,
// the default fill, has its own tests here.
const json kJob = json::parse(R"({"D_over_dp": 3.5, "Lz_mm": 3, "bed_height_mm": 2, "fill": "rounds",
                                  "window": {"t_max_s": 0.04}})");

struct Unbroken {
  JobRun run;
  std::vector<std::string> checkpoints;  ///< the first is the release's
  JobProgress last;                      ///< the last progress report
  std::vector<double> released_z;        ///< the bed at the release (the `released` hook)
  std::string kept_hash, kept_fill;      ///< what it handed to a fill store (JobHooks::fills)
};

std::vector<double> heights(const Simulation& sim) { return {sim.particles().z.begin(), sim.particles().z.end()}; }

/// The unbroken run, once for all tests.
const Unbroken& unbroken() {
  static const Unbroken u = [] {
    Unbroken r;
    JobHooks hooks;
    hooks.checkpoint = [&](const std::string& b) { r.checkpoints.push_back(b); };
    hooks.progress = [&](const JobProgress& p) { r.last = p; };
    hooks.released = [&](const Simulation& sim) { r.released_z = heights(sim); };
    hooks.fills.keep = [&](const std::string& hash, const std::string& b) {
      r.kept_hash = hash;
      r.kept_fill = b;
    };
    r.run = runJob(parseJobSpec(kJob), RunOptions{}, hooks);
    return r;
  }();
  return u;
}

/// The checkpoint written when a run of `spec` from the checkpoint `from`, reporting progress at
/// every sample, is cancelled at the first report for which `stop_when` holds; empty if none.
std::string checkpointWhen(const JobSpec& spec, const std::string& from,
                           const std::function<bool(const JobProgress&)>& stop_when) {
  std::atomic<bool> stop{false};
  std::vector<std::string> saved;
  JobHooks hooks;
  RunOptions now;
  now.progress_every_s = 0.0;
  hooks.progress = [&](const JobProgress& p) {
    if (stop_when(p)) stop = true;
  };
  hooks.cancel = &stop;
  hooks.checkpoint = [&](const std::string& b) { saved.push_back(b); };
  const JobRun first = runJob(spec, now, hooks, from);
  EXPECT_FALSE(first.completed);
  EXPECT_TRUE(first.checkpointed);
  return saved.empty() ? std::string() : saved.back();
}

/// A job checkpoint's bytes with its head edited by `edit`, checksummed anew.
std::string withHead(const std::string& bytes, const std::function<void(json&)>& edit) {
  ContainerMagic magic;
  std::memcpy(magic, bytes.data(), sizeof magic);
  const Container c = unpackContainer(bytes, magic, "test");
  std::uint64_t n = 0;
  std::memcpy(&n, c.payload.data(), sizeof n);
  json head = json::parse(c.payload.substr(sizeof n, n));
  edit(head);
  const std::string text = head.dump();
  const std::uint64_t m = text.size();
  std::string payload(reinterpret_cast<const char*>(&m), sizeof m);
  payload += text;
  payload += c.payload.substr(sizeof n + n);
  return packContainer(magic, c.version, payload);
}

/// The document without what differs from run to run (wall time, threads).
json withoutProvenance(json doc) {
  doc.erase("provenance");
  doc["spec"].erase("threads");
  return doc;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A fresh scratch folder holding kJob as job.json, for the tests that run the CLI.
fs::path jobFolder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "job.json") << kJob.dump();
  return dir;
}

}  // namespace

TEST(Experiment, ResultValidatesAndItsNumbersAgree) {
  const Unbroken& u = unbroken();
  ASSERT_TRUE(u.run.completed);
  const json& r = u.run.result;
  const auto problems = schemaViolations(json::parse(resultSchemaText()), r);
  EXPECT_TRUE(problems.empty()) << (problems.empty() ? "" : problems.front());

  // The spheres: dp from the frame's D; ~2300 of them; as many at the end as after the fill.
  EXPECT_NEAR(r["dp_mm"].get<double>(), r["D_mm"].get<double>() / 3.5, 1e-12);
  EXPECT_NEAR(r["D_mm"].get<double>(), 1.22, 0.03);  // this frame's D, as the default's (docs/engine.md)
  const std::size_t n = r["particles"];
  EXPECT_GT(n, 2000u);
  EXPECT_LT(n, 2600u);
  EXPECT_GT(r["settle_steps"].get<std::uint64_t>(), 0u);
  // The fill's record: its steps (the rounds' and the settling's) and, at the release, the
  // packing of the bed above the frame and of the frame's pores. The pores of a 3 mm frame are
  // below a bulk packing (the struts and walls break it up) and above a loose pour's 0.3;
  // the bed's 1.3 dp-thick slab, 2 dp clear of the frame and of the top, is in a bulk's range.
  const json& fill = r["fill"];
  EXPECT_GT(fill["fill_steps"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(fill["settle_steps"], r["settle_steps"]);
  EXPECT_EQ(fill["steps"].get<std::uint64_t>(),
            fill["fill_steps"].get<std::uint64_t>() + r["settle_steps"].get<std::uint64_t>());
  EXPECT_EQ(fill["bed_phi_paper"], 0.575);
  EXPECT_GT(fill["frame_pore_phi"].get<double>(), 0.3);
  EXPECT_LT(fill["frame_pore_phi"].get<double>(), 0.64);
  EXPECT_GT(fill["bed_phi"].get<double>(), 0.45);
  EXPECT_LT(fill["bed_phi"].get<double>(), 0.66);
  EXPECT_GT(r["provenance"]["release_wall_s"].get<double>(), 0.0);
  EXPECT_LE(r["provenance"]["release_wall_s"].get<double>(), r["provenance"]["wall_s"].get<double>());

  // Exits: they flow at D/dp 3.5 through 3 mm of frame; times sorted, within the window; every
  // exit is in an avalanche (complete or cut by the window).
  const json& ex = r["exits"];
  const std::size_t count = ex["count"];
  // The mean +- 4 sd of packing seeds 1, 2, 3 (their counts: docs/validation.md, "Validation of
  // the experiment").
  EXPECT_GT(count, 150u);
  EXPECT_LT(count, 330u);
  const auto times = u.run.series["exit_times_s"].get<std::vector<double>>();
  ASSERT_EQ(times.size(), count);
  EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
  EXPECT_GE(times.front(), 0.0);
  EXPECT_LE(times.back(), r["window"]["t_end_s"].get<double>());
  EXPECT_GE(r["window"]["t_end_s"].get<double>(), 0.04 - 1e-5);
  const json& c = r["clogs"];
  EXPECT_EQ(c["n_exits"], count);
  const auto aval = c["avalanche_sizes"].get<std::vector<std::size_t>>();
  EXPECT_EQ(std::accumulate(aval.begin(), aval.end(), std::size_t{0}) + c["first_avalanche_size"].get<std::size_t>() +
                c["last_avalanche_size"].get<std::size_t>(),
            count);
  EXPECT_EQ(c["n_clogs"].get<std::size_t>(), c["clog_durations_s"].size());
  EXPECT_EQ(r["state"], c["state"]);
  // Re-insertion kept the count: what left below the removal plane had exited first.
  EXPECT_LE(ex["reinserted"].get<std::size_t>(), count);
  EXPECT_GT(ex["reinserted"].get<std::size_t>(), count / 2);

  // Q(t) holds every exit; Fr_m is Q_m / (S_P rho_p sqrt(g dp)); Q_m counts the exits after the
  // warm-up.
  const double mass = 2000.0 * M_PI / 6.0 * std::pow(1e-3 * r["dp_mm"].get<double>(), 3);
  double binned = 0.0;
  for (double q : ex["Q_kg_per_s"]) binned += q * ex["Q_bin_s"].get<double>() / mass;
  EXPECT_NEAR(binned, static_cast<double>(count), 1e-6 * static_cast<double>(count));
  const json& f = r["flow_rate"];
  const double warmup = f["warmup_s"];
  const double T = r["window"]["t_end_s"];
  const auto after = static_cast<double>(times.end() - std::lower_bound(times.begin(), times.end(), warmup));
  EXPECT_NEAR(f["Q_m_kg_per_s"].get<double>(), after * mass / (T - warmup), 1e-12);
  EXPECT_NEAR(f["Fr_m"].get<double>(),
              f["Q_m_kg_per_s"].get<double>() / (18e-6 * 2000.0 * std::sqrt(9.81 * 1e-3 * r["dp_mm"].get<double>())),
              1e-12);
  EXPECT_EQ(f["U0_m_per_s"], "open");
  EXPECT_TRUE(f["Q_eq1_kg_per_s"].is_null());
  // The last progress report is the result's: exits, clogs and the window's mean Q.
  EXPECT_EQ(u.last.phase, JobPhase::Done);
  EXPECT_EQ(u.last.exits, count);
  EXPECT_EQ(u.last.clogs, c["n_clogs"].get<std::uint64_t>());
  EXPECT_EQ(u.last.Q_kg_per_s, f["Q_mean_kg_per_s"].get<double>());
  // The bed during the flow (2 mm, six dp, under a free top): looser than a bulk random packing
  // (~0.6), as a dilated, thin bed is; the band holds seeds 1-3 (docs/validation.md).
  EXPECT_GT(f["bed_phi"].get<double>(), 0.535);
  EXPECT_LT(f["bed_phi"].get<double>(), 0.57);
  // Near the outlet: looser than the bed, and agitated.
  const json& no = r["near_outlet"];
  EXPECT_NEAR(no["height_mm"].get<double>(), 2.0 * r["D_mm"].get<double>(), 1e-12);
  // The band holds seeds 1-3 (docs/validation.md).
  EXPECT_GT(no["phi"].get<double>(), 0.30);
  EXPECT_LT(no["phi"].get<double>(), 0.42);
  EXPECT_GT(no["T_g_J"].get<double>(), 0.0);
  // The series hold the exits, one id each; the result document only their count.
  EXPECT_EQ(u.run.series["exit_ids"].size(), count);
  EXPECT_FALSE(ex.contains("times_s"));
}

TEST(Experiment, AStoppedAndResumedRunEndsWithTheSameResult) {
  const Unbroken& u = unbroken();
  ASSERT_FALSE(u.checkpoints.empty());
  const JobSpec spec = parseJobSpec(kJob);
  // From the release, stopped a third of the way through the window...
  const std::string saved = checkpointWhen(spec, u.checkpoints.front(), [](const JobProgress& p) {
    return p.phase == JobPhase::Flowing && p.flow_time_s > 0.013;
  });
  ASSERT_FALSE(saved.empty());
  // ... then resumed to the end, on two threads: the same document (the engine's results do not
  // depend on the thread count).
  RunOptions two;
  two.threads = 2;
  std::vector<JobProgress> reports;
  JobHooks watch;
  watch.progress = [&](const JobProgress& p) { reports.push_back(p); };
  const JobRun second = runJob(spec, two, watch, saved);
  ASSERT_TRUE(second.completed);
  // Its progress goes on from the checkpoint's, never back to a frame phase at 0.
  ASSERT_FALSE(reports.empty());
  EXPECT_EQ(reports.front().phase, JobPhase::Flowing);
  EXPECT_GT(reports.front().flow_time_s, 0.013);
  EXPECT_EQ(withoutProvenance(second.result), withoutProvenance(u.run.result));
  EXPECT_EQ(second.series, u.run.series);
  // A checkpoint of another job, or a damaged one, is refused by name.
  json other = kJob;
  other["mu_s"] = 0.4;
  EXPECT_THROW(runJob(parseJobSpec(other), RunOptions{}, JobHooks{}, saved), InputError);
  std::string bad = saved;
  bad[bad.size() / 2] ^= 0x10;
  try {
    runJob(spec, RunOptions{}, JobHooks{}, bad);
    ADD_FAILURE() << "a damaged checkpoint was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
}

// The per-exit speeds and radii that an orifice's profile is built from travel in the checkpoint:
// an orifice job stopped during its flow and resumed ends with the unbroken run's profile, to the
// bit.
TEST(Experiment, AResumedOrificeJobKeepsItsProfile) {
  const JobSpec spec = parseJobSpec(json::parse(R"({"D_over_dp": 3.5, "Lz_mm": 3, "bed_height_mm": 2,
                                                    "geometry": "orifice", "Do_over_dp": 7,
                                                    "window": {"t_max_s": 0.025}})"));
  std::vector<std::string> release;
  JobHooks keep;
  keep.checkpoint = [&](const std::string& b) { release.push_back(b); };
  const JobRun unbroken = runJob(spec, RunOptions{}, keep);
  ASSERT_TRUE(unbroken.completed);
  ASSERT_TRUE(unbroken.result.contains("orifice_profile"));
  ASSERT_GT(unbroken.result["exits"]["count"].get<std::size_t>(), 50u);
  const std::string saved = checkpointWhen(
      spec, release.front(), [](const JobProgress& p) { return p.phase == JobPhase::Flowing && p.exits > 20; });
  ASSERT_FALSE(saved.empty());
  const JobRun resumed = runJob(spec, RunOptions{}, JobHooks{}, saved);
  ASSERT_TRUE(resumed.completed);
  EXPECT_EQ(resumed.result["orifice_profile"], unbroken.result["orifice_profile"]);
  EXPECT_EQ(resumed.series, unbroken.series);
}

// A cancel during the fill ends the job there: nothing to checkpoint (a half-filled box), and
// the run says so. The fill reports its rounds as they go.
TEST(Experiment, ACancelDuringTheFillEndsItWithoutACheckpoint) {
  std::atomic<bool> stop{false};
  int checkpoints = 0;
  JobPhase last_phase = JobPhase::Frame;
  std::size_t placed = 0;
  JobHooks hooks;
  RunOptions options;
  options.progress_every_s = 0.0;
  hooks.progress = [&](const JobProgress& p) {
    last_phase = p.phase;
    placed = p.fill_placed;
    if (p.phase == JobPhase::Filling && p.fill_round >= 1) stop = true;
  };
  hooks.cancel = &stop;
  hooks.checkpoint = [&](const std::string&) { ++checkpoints; };
  const JobRun r = runJob(parseJobSpec(kJob), options, hooks);
  EXPECT_FALSE(r.completed);
  EXPECT_FALSE(r.checkpointed);
  EXPECT_EQ(checkpoints, 0);
  EXPECT_EQ(last_phase, JobPhase::Filling);
  EXPECT_GT(placed, 0u);  // the fill reported its first round's spheres
}

// The growth fill ("fill": "growth"): a cancel during the growth is heard after the increment
// under way and checkpoints there; resumed, the job ends with the unbroken run's result, bit for
// bit. The result records the fill (its 5,000 steps of growth, the settling's, the packing
// fractions) and validates.
TEST(Experiment, AGrowthFillJobReportsItsIncrementsAndItsFill) {
  json spec = kJob;
  spec["fill"] = "growth";
  spec["window"]["t_max_s"] = 0.005;
  std::atomic<bool> stop{false};
  int increment = 0;
  double radius_fraction = 0;
  std::vector<std::string> saved;
  JobHooks hooks;
  RunOptions options;
  options.progress_every_s = 0.0;
  hooks.progress = [&](const JobProgress& p) {
    EXPECT_TRUE(p.phase != JobPhase::Filling || p.fill_method == FillMethod::Growth);
    increment = p.fill_increment;
    radius_fraction = p.fill_radius_fraction;
    if (p.phase == JobPhase::Filling && p.fill_increment >= 3) stop = true;
  };
  hooks.cancel = &stop;
  hooks.checkpoint = [&](const std::string& b) { saved.push_back(b); };
  const JobRun cancelled = runJob(parseJobSpec(spec), options, hooks);
  EXPECT_FALSE(cancelled.completed);
  EXPECT_TRUE(cancelled.checkpointed);
  EXPECT_EQ(increment, 3);           // the stop is heard before the next increment
  EXPECT_GT(radius_fraction, 0.71);  // inserted at (0.2 / 0.57)^(1/3) = 0.705 of full, grown 3 of 100
  EXPECT_LT(radius_fraction, 0.72);
  ASSERT_EQ(saved.size(), 1u);
  const JobCheckpoint at = unpackJobCheckpoint(saved.back());
  EXPECT_EQ(at.state.phase, JobPhase::Filling);
  EXPECT_EQ(at.state.fill_increment, 3);

  std::vector<int> increments_after;
  JobHooks watch;
  watch.progress = [&](const JobProgress& p) {
    if (p.phase == JobPhase::Filling) increments_after.push_back(p.fill_increment);
  };
  const JobRun resumed = runJob(parseJobSpec(spec), options, watch, saved.back());
  const JobRun run = runJob(parseJobSpec(spec), RunOptions{}, JobHooks{});
  ASSERT_TRUE(resumed.completed);
  ASSERT_TRUE(run.completed);
  ASSERT_FALSE(increments_after.empty());
  EXPECT_EQ(increments_after.front(), 3);  // it goes on from the checkpoint's increment
  EXPECT_EQ(withoutProvenance(resumed.result), withoutProvenance(run.result));
  EXPECT_EQ(resumed.series, run.series);
  const json& r = run.result;
  const auto problems = schemaViolations(json::parse(resultSchemaText()), r);
  EXPECT_TRUE(problems.empty()) << (problems.empty() ? "" : problems.front());
  EXPECT_EQ(r["spec"]["fill"], "growth");
  const json& fill = r["fill"];
  EXPECT_EQ(fill["method"], "growth");
  EXPECT_EQ(fill["fill_steps"], 5000);
  EXPECT_EQ(fill["settle_steps"], r["settle_steps"]);
  EXPECT_EQ(fill["steps"].get<std::uint64_t>(), 5000 + r["settle_steps"].get<std::uint64_t>());
  // The frame's pores: the growth fills them at 0.58 (1 - 0.78 / 3.5) = 0.45 of their volume at
  // full size; the settling may only compact them, and a bulk's 0.64 bounds them above.
  EXPECT_GT(fill["frame_pore_phi"].get<double>(), 0.4);
  EXPECT_LT(fill["frame_pore_phi"].get<double>(), 0.64);
}

// Progress counts the job's particle-steps as it goes (the daemon's sweep progress adds them up),
// and its ETA runs to the job's end from every phase: in the growth and the settling it holds at
// least the window's steps at the rate reported (before, the settling's ETA read 0 whenever the
// creeping bed's KE rose, and the growth's was unknown).
TEST(Experiment, ProgressCountsTheJobsWorkAndItsEtaRunsToTheJobsEnd) {
  json spec = kJob;
  spec["fill"] = "growth";
  spec["window"]["t_max_s"] = 0.005;
  std::vector<JobProgress> seen;
  JobHooks hooks;
  RunOptions options;
  options.progress_every_s = 0.0;
  hooks.progress = [&](const JobProgress& p) { seen.push_back(p); };
  const JobRun run = runJob(parseJobSpec(spec), options, hooks);
  ASSERT_TRUE(run.completed);
  const double window_steps = 0.005 / run.result["dt_s"].get<double>();
  int before_release = 0;
  double counted = 0;
  for (const JobProgress& p : seen) {
    EXPECT_GE(p.particle_steps, counted);
    counted = p.particle_steps;
    if ((p.phase != JobPhase::Filling && p.phase != JobPhase::Settling) || p.particle_steps_per_s <= 0) continue;
    ++before_release;
    EXPECT_GE(p.eta_s, (1 - 1e-9) * window_steps * static_cast<double>(p.particles) / p.particle_steps_per_s)
        << phaseName(p.phase) << " at t = " << p.sim_time_s << " s";
  }
  EXPECT_GT(before_release, 10);
  ASSERT_EQ(seen.back().phase, JobPhase::Done);
  EXPECT_EQ(seen.back().particle_steps, run.result["provenance"]["particle_steps"].get<double>());
}

TEST(Experiment, PoreflowRunStopsOnSigtermAndResumes) {
  const Unbroken& u = unbroken();
  const fs::path dir = jobFolder("poreflow-run");
  // Start from the release (as if a first run had got there), to keep the test short.
  std::ofstream(dir / "checkpoint.pfjob", std::ios::binary) << u.checkpoints.front();
  const std::string err = (dir / "stderr.txt").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen(err.c_str(), "w", stderr);
    ::execl(POREFLOW_BINARY, POREFLOW_BINARY, "run", (dir / "job.json").c_str(), "--out", dir.c_str(), "--resume",
            "--progress-every", "0.2", static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  // Wait until it flows past 0.01 s, then SIGTERM.
  bool flowing = false;
  for (int k = 0; k < 1200 && !flowing; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::string text = slurp(err);
    for (std::size_t at = text.find("[flowing] t = "); at != std::string::npos;
         at = text.find("[flowing] t = ", at + 1))
      flowing = flowing || std::stod(text.substr(at + 14)) > 0.01;
  }
  ASSERT_TRUE(flowing) << slurp(err);
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << slurp(err);
  EXPECT_EQ(WEXITSTATUS(status), 75) << slurp(err);  // stopped, resumable
  EXPECT_NE(slurp(err).find("stopped; checkpoint in"), std::string::npos) << slurp(err);
  EXPECT_FALSE(fs::exists(dir / "result.json"));
  EXPECT_NE(slurp(dir / "checkpoint.pfjob"), u.checkpoints.front());  // a later one
  // Resumed to the end: the unbroken run's document.
  const std::string cmd = std::string(POREFLOW_BINARY) + " run " + (dir / "job.json").string() + " --out " +
                          dir.string() + " --resume --quiet 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  const json doc = json::parse(slurp(dir / "result.json"));
  EXPECT_EQ(withoutProvenance(doc), withoutProvenance(u.run.result));
  EXPECT_TRUE(fs::exists(dir / "series.json"));
  fs::remove_all(dir);
}

// A finished run extended to a longer window continues from its last state (the checkpoint of
// the end): the fill and the flow already done are not recomputed, its exits up to the old
// window's end are the shorter run's, and the result says what it extended.
TEST(Experiment, AFinishedRunExtendsToALongerWindowFromItsLastState) {
  const Unbroken& u = unbroken();
  json longer = kJob;
  longer["window"]["t_max_s"] = 0.05;
  const JobSpec spec = parseJobSpec(longer);
  std::vector<JobPhase> phases;
  JobHooks hooks;
  RunOptions options;
  options.progress_every_s = 0.0;
  hooks.progress = [&](const JobProgress& p) { phases.push_back(p.phase); };
  const JobRun r = runJob(spec, options, hooks, u.checkpoints.back());  // the end's checkpoint
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(std::count(phases.begin(), phases.end(), JobPhase::Filling), 0);
  EXPECT_EQ(std::count(phases.begin(), phases.end(), JobPhase::Settling), 0);
  const auto short_t = u.run.series["exit_times_s"].get<std::vector<double>>();
  const auto long_t = r.series["exit_times_s"].get<std::vector<double>>();
  const auto short_ids = u.run.series["exit_ids"].get<std::vector<std::uint64_t>>();
  const auto long_ids = r.series["exit_ids"].get<std::vector<std::uint64_t>>();
  ASSERT_GE(long_t.size(), short_t.size());
  EXPECT_TRUE(std::equal(short_t.begin(), short_t.end(), long_t.begin()));
  EXPECT_TRUE(std::equal(short_ids.begin(), short_ids.end(), long_ids.begin()));
  EXPECT_GE(r.result["window"]["t_end_s"].get<double>(), 0.05 - 1e-5);
  const json& from = r.result["provenance"]["extended_from"];
  EXPECT_EQ(from["spec_hash"], u.run.result["spec_hash"]);
  EXPECT_NEAR(from["t_end_s"].get<double>(), u.run.result["window"]["t_end_s"].get<double>(), 1e-12);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r.result).empty());
  // Shortened, or another setup: refused by name.
  json shorter = kJob;
  shorter["window"]["t_max_s"] = 0.02;
  try {
    runJob(parseJobSpec(shorter), options, JobHooks{}, u.checkpoints.back());
    ADD_FAILURE() << "a shorter window was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("extended, not shortened"), std::string::npos) << e.what();
  }
}

// A kept fill serves a job of the same fill hash (here: a shorter window and its own t_c_s): it
// starts at the release from the very state the unbroken run settled to, so it neither fills nor
// settles, flows out the same spheres at the same times up to its end, reports the same fill,
// and its provenance names the job that settled it.
TEST(Experiment, AJobOfAKeptFillStartsAtTheReleaseAndFlowsAsItsOwnFillWould) {
  const Unbroken& u = unbroken();
  json shorter = kJob;
  shorter["window"]["t_max_s"] = 0.02;
  shorter["t_c_s"] = 0.001;
  const JobSpec spec = parseJobSpec(shorter);
  ASSERT_FALSE(u.kept_fill.empty());
  EXPECT_EQ(u.kept_hash, spec.fill_hash);
  EXPECT_EQ(u.run.result["fill"]["fill_hash"], spec.fill_hash);
  std::vector<std::string> asked, kept, warnings;
  std::vector<JobPhase> phases;
  std::vector<double> released_z;
  JobHooks hooks;
  RunOptions options;
  options.progress_every_s = 0.0;
  hooks.fills.find = [&](const std::string& hash) -> std::optional<std::string> {
    asked.push_back(hash);
    return u.kept_fill;
  };
  hooks.fills.keep = [&](const std::string& hash, const std::string&) { kept.push_back(hash); };
  hooks.progress = [&](const JobProgress& p) { phases.push_back(p.phase); };
  hooks.warning = [&](const std::string& w) { warnings.push_back(w); };
  hooks.released = [&](const Simulation& sim) { released_z = heights(sim); };
  const JobRun r = runJob(spec, options, hooks);
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(asked, std::vector<std::string>{spec.fill_hash});
  EXPECT_TRUE(kept.empty());
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  EXPECT_EQ(std::count(phases.begin(), phases.end(), JobPhase::Filling), 0);
  EXPECT_EQ(std::count(phases.begin(), phases.end(), JobPhase::Settling), 0);
  EXPECT_EQ(released_z, u.released_z);
  const auto t = r.series["exit_times_s"].get<std::vector<double>>();
  const auto ids = r.series["exit_ids"].get<std::vector<std::uint64_t>>();
  const auto t_all = u.run.series["exit_times_s"].get<std::vector<double>>();
  const auto ids_all = u.run.series["exit_ids"].get<std::vector<std::uint64_t>>();
  ASSERT_GT(t.size(), 10u);
  ASSERT_LT(t.size(), t_all.size());
  EXPECT_TRUE(std::equal(t.begin(), t.end(), t_all.begin()));
  EXPECT_TRUE(std::equal(ids.begin(), ids.end(), ids_all.begin()));
  EXPECT_GT(t_all[t.size()], r.series["t_end_s"].get<double>());  // the next exit came after its end
  EXPECT_EQ(r.result["fill"], u.run.result["fill"]);
  EXPECT_EQ(r.result["settle_steps"], u.run.result["settle_steps"]);
  const json& reused = r.result["provenance"]["fill_reused"];
  EXPECT_EQ(reused["fill_hash"], spec.fill_hash);
  EXPECT_EQ(reused["spec_hash"], u.run.result["spec_hash"]);
  EXPECT_GT(reused["release_wall_s"].get<double>(), 0.0);
  EXPECT_FALSE(u.run.result["provenance"].contains("fill_reused"));
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r.result).empty());
}

// What the store hands back is checked before it is used: damaged bytes, another fill's state, a
// settling's checkpoint (not settled yet), a fill settled by another version or another build of
// the engine, and a store that throws are each reported once, and the job fills its own
// bed (it is cancelled here as its fill begins: the fill is the point).
TEST(Experiment, AKeptFillThatIsDamagedOrAnothersIsReportedAndTheJobFillsAnew) {
  const Unbroken& u = unbroken();
  ASSERT_FALSE(u.kept_fill.empty());
  std::string damaged = u.kept_fill;
  damaged[damaged.size() / 2] ^= 0x20;
  json other = kJob;
  other["mu_s"] = 0.4;
  struct Case {
    const char* name;
    json spec;
    std::function<std::optional<std::string>()> find;
    const char* says;
  };
  const Case cases[] = {
      {"damaged", kJob, [&] { return std::optional<std::string>(damaged); }, "kept fill"},
      {"another fill's", other, [&] { return std::optional<std::string>(u.kept_fill); },
       "not a settled fill of this job's inputs"},
      {"one taken while settling", kJob,
       [&] { return withHead(u.kept_fill, [](json& h) { h["state"]["settled_fill"] = false; }); },
       "not a settled fill of this job's inputs"},
      {"another version's", kJob, [&] { return withHead(u.kept_fill, [](json& h) { h["version"] = "0.4.9"; }); },
       "settled by another build (poreflow 0.4.9"},
      {"another engine's", kJob,
       [&] { return withHead(u.kept_fill, [](json& h) { h["engine_source"] = "0123456789abcdef"; }); },
       "engine 0123456789ab;"},
      {"a failing store", kJob, []() -> std::optional<std::string> { throw IoError("cannot read /fills/x.pffill"); },
       "cannot read /fills/x.pffill"}};
  for (const Case& c : cases) {
    std::atomic<bool> stop{false};
    std::vector<std::string> warnings;
    bool filled = false;
    JobHooks hooks;
    RunOptions options;
    options.progress_every_s = 0.0;
    hooks.cancel = &stop;
    hooks.fills.find = [&](const std::string&) { return c.find(); };
    hooks.progress = [&](const JobProgress& p) {
      if (p.phase == JobPhase::Filling) filled = stop = true;
    };
    hooks.warning = [&](const std::string& w) { warnings.push_back(w); };
    const JobRun r = runJob(parseJobSpec(c.spec), options, hooks);
    EXPECT_FALSE(r.completed) << c.name;
    EXPECT_TRUE(filled) << c.name;
    ASSERT_EQ(warnings.size(), 1u) << c.name;
    EXPECT_NE(warnings[0].find("the kept fill is not used"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find(c.says), std::string::npos) << warnings[0];
  }
}

// A checkpoint that cannot be written (disk full, EIO) is reported and the run goes on to its
// result, the same as an unbroken run's.
TEST(Experiment, ARunSurvivesFailingCheckpointWrites) {
  const Unbroken& u = unbroken();
  std::vector<std::string> warnings;
  int tries = 0;
  JobHooks hooks;
  RunOptions options;
  options.checkpoint_every_s = 0.0;  // try one at every step of the loop that may write one
  hooks.checkpoint = [&](const std::string&) {
    ++tries;
    throw IoError("cannot write /full/checkpoint.pfjob.tmp: No space left on device");
  };
  hooks.warning = [&](const std::string& w) { warnings.push_back(w); };
  const JobRun r = runJob(parseJobSpec(kJob), options, hooks, u.checkpoints.front());
  ASSERT_TRUE(r.completed);
  EXPECT_GT(tries, 10);
  EXPECT_EQ(warnings.size(), static_cast<std::size_t>(tries));
  EXPECT_NE(warnings.front().find("No space left on device"), std::string::npos) << warnings.front();
  EXPECT_EQ(withoutProvenance(r.result), withoutProvenance(u.run.result));
}

// The fill, the settling and the flow at 2 threads give the 1-thread result bit for bit: each
// particle's forces are summed in one order whatever the threads (ForceLoop.cpp).
TEST(Experiment, TwoThreadsGiveTheOneThreadResult) {
  if (usableCpus() < 2) GTEST_SKIP() << "this process may use one CPU only";
  RunOptions options;
  options.threads = 2;
  const JobRun r = runJob(parseJobSpec(kJob), options, JobHooks{});
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(r.result["provenance"]["threads"], 2);
  EXPECT_EQ(withoutProvenance(r.result), withoutProvenance(unbroken().run.result));
  EXPECT_EQ(r.series, unbroken().run.series);
}

// A job's model switches act from the release: the fill and the settling run the paper's law,
// so the variants of one point start from the very same bed (bitwise), and only the flow
// differs. The unguarded, untwisting rolling torque of LIGGGHTS changes every exit after it.
TEST(Experiment, ModelSwitchesActFromTheReleaseOnTheSameSettledBed) {
  json spec = kJob;
  spec["model"] = {{"rolling_guard", false}, {"rolling_resists_twist", false}, {"rolling_normal_force", "elastic"}};
  std::vector<double> released_z;
  JobHooks hooks;
  hooks.released = [&](const Simulation& sim) {
    released_z = heights(sim);
    EXPECT_FALSE(sim.config().model.rolling_guard);  // switched at the release
  };
  const JobRun r = runJob(parseJobSpec(spec), RunOptions{}, hooks);
  ASSERT_TRUE(r.completed);
  ASSERT_FALSE(unbroken().released_z.empty());
  EXPECT_EQ(released_z, unbroken().released_z);
  EXPECT_NE(r.series["exit_times_s"], unbroken().run.series["exit_times_s"]);
  EXPECT_EQ(r.result["spec"]["model"]["rolling_guard"], false);
  // So the paper's law's kept fill serves it: started from it, the switched job flows as above.
  JobHooks kept;
  kept.fills.find = [](const std::string&) { return std::optional<std::string>(unbroken().kept_fill); };
  const JobRun from_kept = runJob(parseJobSpec(spec), RunOptions{}, kept);
  ASSERT_TRUE(from_kept.completed);
  EXPECT_TRUE(from_kept.result["provenance"].contains("fill_reused"));
  EXPECT_EQ(from_kept.series, r.series);
}

// With `reinsert: false` the bed drains: from the same released bed, nothing is re-inserted and the
// spheres removed below the outlet (each exited first) are gone at the end, where the paper's
// protocol puts them back on top.
TEST(Experiment, ADrainingJobReinsertsNothing) {
  json spec = kJob;
  spec["reinsert"] = false;
  std::vector<double> released_z;
  JobProgress last;
  JobHooks hooks;
  hooks.released = [&](const Simulation& sim) { released_z = heights(sim); };
  hooks.progress = [&](const JobProgress& p) { last = p; };
  const JobRun r = runJob(parseJobSpec(spec), RunOptions{}, hooks);
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(released_z, unbroken().released_z);
  const std::size_t n = released_z.size(), exits = r.result["exits"]["count"];
  EXPECT_EQ(r.result["exits"]["reinserted"], 0);
  EXPECT_EQ(r.result["exits"]["reinsert_pending"], 0);
  EXPECT_EQ(r.result["particles"], last.particles);  // the count at the end
  EXPECT_LT(last.particles, n);
  EXPECT_GE(last.particles, n - exits);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r.result).empty());
  // The unbroken run re-inserted what it removed (or holds it pending).
  const json& ux = unbroken().run.result["exits"];
  EXPECT_EQ(unbroken().last.particles + ux["reinsert_pending"].get<std::size_t>(), unbroken().released_z.size());
  EXPECT_GT(ux["reinserted"].get<std::size_t>(), 0u);
}

// `poreflow run --write-liggghts-at-release P` writes the released bed as LIGGGHTS reads it
// (tests/validation/liggghts/discharge.in): P.data with every sphere at its released height,
// P.stl with the frame, P.json with the settings the deck takes.
TEST(Experiment, PoreflowRunWritesTheReleasedBedForLiggghts) {
  const Unbroken& u = unbroken();
  const fs::path dir = jobFolder("poreflow-release");
  const std::string prefix = (dir / "release").string();
  const std::string cmd = std::string(POREFLOW_BINARY) + " run " + (dir / "job.json").string() + " --out " +
                          (dir / "run").string() + " --quiet --write-liggghts-at-release " + prefix + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const json settings = json::parse(slurp(prefix + ".json"));
  EXPECT_EQ(settings["particles"], u.released_z.size());
  EXPECT_GT(settings["dt_s"].get<double>(), 0.0);
  EXPECT_EQ(settings["mu_r"], 0.3);
  // The Atoms section: "id type diameter density x y z", in the released order.
  std::istringstream data(slurp(prefix + ".data"));
  std::string line;
  while (std::getline(data, line) && line != "Atoms") {
  }
  std::vector<double> z;
  while (std::getline(data, line) && line != "Velocities") {
    std::istringstream row(line);
    double id, type, d, rho, x, y, zi;
    if (row >> id >> type >> d >> rho >> x >> y >> zi) z.push_back(zi);
  }
  EXPECT_EQ(z, u.released_z);
  const std::string stl = slurp(prefix + ".stl");
  EXPECT_EQ(stl.rfind("solid frame", 0), 0u);
  EXPECT_GT(std::count(stl.begin(), stl.end(), '\n'), 1000);
  fs::remove_all(dir);
}

// The same frame and bed under a plate that descends at U0 = 10 mm/s: the plate limits the
// flow to at most what it sweeps, rho_p phi Lx Ly U0 (Eq. 1), below the open flow's Q. The
// window holds only 1.7 dp of plate travel, and the first layer crosses z = 0 after ~17 ms, so
// the window's mean is well below Eq. 1 (seed 1's: docs/validation.md); the long tier checks
// Eq. 1 to 5% over many layers (test_experiment_long.cpp).
TEST(Experiment, APlateJobIsLimitedByItsPlate) {
  json job = kJob;
  job["U0_m_per_s"] = 0.01;
  job["window"]["t_max_s"] = 0.06;
  const JobRun r = runJob(parseJobSpec(job), RunOptions{}, JobHooks{});
  ASSERT_TRUE(r.completed);
  const json& f = r.result["flow_rate"];
  ASSERT_TRUE(f["Q_eq1_kg_per_s"].is_number());
  const double eq1 = f["Q_eq1_kg_per_s"], Q = f["Q_mean_kg_per_s"];
  EXPECT_NEAR(eq1, 2000.0 * f["bed_phi"].get<double>() * 18e-6 * 0.01, 1e-12 * eq1);
  EXPECT_LE(Q, 1.05 * eq1);
  EXPECT_GT(Q, 0.3 * eq1);
  EXPECT_TRUE(f["Fr_m"].is_null());  // Fr_m is the open flow's
  EXPECT_EQ(f["U0_m_per_s"], 0.01);
  EXPECT_TRUE(schemaViolations(json::parse(resultSchemaText()), r.result).empty());
}
