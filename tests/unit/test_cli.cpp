// The CLI as a user runs it: a real process, real files.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/experiment/JobSpec.hpp"
#include "orchestrator/jobdir/JobDirectory.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int status;
  std::string out;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(POREFLOW_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t k = std::fread(buf, 1, sizeof buf, p)) out.append(buf, k);
  const int status = pclose(p);
  return {WEXITSTATUS(status), out};
}

}  // namespace

TEST(Cli, SimSchemaIsTheCommittedSchema) {
  const Result r = run("sim --schema");
  EXPECT_EQ(r.status, 0);
  std::ifstream f(std::string(POREFLOW_SOURCE_DIR) + "/schema/scene.schema.json");
  std::stringstream s;
  s << f.rdbuf();
  EXPECT_EQ(nlohmann::json::parse(r.out), nlohmann::json::parse(s.str()));
}

TEST(Cli, SimRunsASceneAndWritesCsv) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "drop.json") << R"({
    "materials": [{"name": "g", "e": 0.6}],
    "box": {"lo_m": [-0.001, -0.001, 0], "hi_m": [0.001, 0.001, 0.002], "boundaries": ["open", "open", "walls"]},
    "particles": [{"position_m": [0, 0, 0.00016], "velocity_m_per_s": [0, 0, -0.5], "radius_m": 0.00015}],
    "gravity_m_per_s2": [0, 0, 0], "dt_s": 1e-8, "steps": 6000, "output": {"every": 6000}})";
  const Result r = run("sim " + (dir / "drop.json").string() + " --out " + (dir / "t.csv").string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("ETA"), std::string::npos) << r.out;  // progress is shown
  std::ifstream csv(dir / "t.csv");
  std::string header, first, last;
  std::getline(csv, header);
  std::getline(csv, first);
  std::getline(csv, last);
  EXPECT_EQ(header.rfind("step,time_s,id,x_m", 0), 0u);
  EXPECT_EQ(last.rfind("6000,", 0), 0u);
  // The sphere bounced off the floor: vz (column 9) is positive at the end.
  std::stringstream ls(last);
  std::string cell;
  for (int c = 0; c < 9; ++c) std::getline(ls, cell, ',');
  EXPECT_GT(std::stod(cell), 0.25);
  fs::remove_all(dir);
}

TEST(Cli, BadSceneGetsANamedErrorAndStatus2) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "bad.json")
      << R"({"materials": [{"name": "g", "e": -1}], "box": {"lo_m": [0,0,0], "hi_m": [1,1,1]}, "steps": 1})";
  const Result r = run("sim " + (dir / "bad.json").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("scene.materials[0]"), std::string::npos) << r.out;
  std::ofstream(dir / "broken.json") << "{not json";
  const Result b = run("sim " + (dir / "broken.json").string());
  EXPECT_EQ(b.status, 2);
  EXPECT_NE(b.out.find("malformed JSON"), std::string::npos) << b.out;
  fs::remove_all(dir);
}

TEST(Cli, BenchRejectsBadOptions) {
  const Result r = run("bench --case nope");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("bed, pour, orifice, frame or point"), std::string::npos) << r.out;
  const Result t = run("bench --case pour --threads two");
  EXPECT_EQ(t.status, 2);
  EXPECT_NE(t.out.find("--threads expects an integer, got 'two'"), std::string::npos) << t.out;
  const Result s = run("bench --case pour --steps 0");
  EXPECT_EQ(s.status, 2);
  EXPECT_NE(s.out.find("--steps must be >= 1"), std::string::npos) << s.out;
  const Result z = run("bench --case pour --threads 0");
  EXPECT_EQ(z.status, 2);
  EXPECT_NE(z.out.find("--threads must lie in [1, 256]"), std::string::npos) << z.out;
  const Result v = run("bench --case pour --simd sse9");
  EXPECT_EQ(v.status, 2);
  EXPECT_NE(v.out.find("--simd must be baseline, avx2 or avx512 (got 'sse9')"), std::string::npos) << v.out;
}

TEST(Cli, BenchPourPrintsTheScriptInterface) {
  // A short real run: the JSON keys other tools read (docs/benchmarks.md).
  const Result r = run("bench --case pour --steps 20 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  for (const char* key : {"case", "particles", "steps", "threads", "dt_s", "wall_s", "particle_steps_per_second"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["case"], "pour");
  EXPECT_EQ(j["particles"], 20000);
  EXPECT_EQ(j["steps"], 20);
  EXPECT_EQ(j["dt_s"], 2.32e-6);
  EXPECT_TRUE(j["simd"] == "avx512" || j["simd"] == "avx2" || j["simd"] == "baseline") << j["simd"];
  const Result b = run("bench --case pour --steps 20 --json --simd baseline");
  ASSERT_EQ(b.status, 0) << b.out;
  EXPECT_EQ(nlohmann::json::parse(b.out.substr(b.out.find('{')))["simd"], "baseline");
  EXPECT_GT(j["particle_steps_per_second"].get<double>(), 0.0);
}

// The point case on a small job: the fill runs once and is cached by the setup's hash, the
// timed flow extends the released state (so it is the same flow every time: the same exits),
// and --refill fills again.
TEST(Cli, BenchPointTimesItsFillOnceAndAFlowWindow) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_point_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "job.json") << R"({"D_over_dp": 2, "Lz_mm": 3, "bed_height_mm": 2})";
  const std::string args = "bench --case point --spec " + (dir / "job.json").string() +
                           " --window-s 0.03 --cache-dir " + (dir / "cache").string() + " --json";
  auto point = [](const Result& r) { return nlohmann::json::parse(r.out.substr(r.out.rfind("\n{") + 1)); };
  const Result first = run(args);
  ASSERT_EQ(first.status, 0) << first.out;
  const auto a = point(first);
  EXPECT_EQ(a["case"], "point");
  EXPECT_EQ(a["fill"]["cached"], false);
  EXPECT_EQ(a["fill"]["method"], "growth");  // the default
  EXPECT_GT(a["fill"]["steps"].get<double>(), 1000);
  EXPECT_GT(a["fill"]["core_s"].get<double>(), 0);
  EXPECT_GT(a["particles"].get<int>(), 100);
  // The fill run ends at its first sample past its 1e-4 s of flow, so the timed flow falls
  // short of the window by that overshoot, a few steps.
  EXPECT_NEAR(a["flow"]["simulated_s"].get<double>(), 0.03, 1e-4);
  EXPECT_GT(a["flow"]["core_s_per_simulated_s"].get<double>(), 0);
  EXPECT_GT(a["flow"]["exits"].get<int>(), 0);  // the bed drains: a window of flow, not of rest
  const std::string cached = (dir / "cache" / ("point-" + a["setup_hash"].get<std::string>())).string();
  EXPECT_TRUE(fs::exists(cached + ".ckpt") && fs::exists(cached + ".json")) << cached;

  const Result again = run(args);
  ASSERT_EQ(again.status, 0) << again.out;
  const auto b = point(again);
  EXPECT_EQ(b["fill"]["cached"], true);
  EXPECT_EQ(b["fill"]["core_s"], a["fill"]["core_s"]);
  EXPECT_EQ(b["flow"]["exits"], a["flow"]["exits"]);
  EXPECT_EQ(b["spec_hash"], a["spec_hash"]);

  const Result refilled = run(args + " --refill");
  ASSERT_EQ(refilled.status, 0) << refilled.out;
  EXPECT_EQ(point(refilled)["fill"]["cached"], false);
  EXPECT_EQ(point(refilled)["flow"]["exits"], a["flow"]["exits"]);  // the fill is deterministic too

  std::ofstream(dir / "plate.json") << R"({"D_over_dp": 2, "Lz_mm": 3, "bed_height_mm": 2, "U0_m_per_s": 0.01})";
  const Result plate = run("bench --case point --spec " + (dir / "plate.json").string());
  EXPECT_EQ(plate.status, 2);  // refused before a fill it could not extend
  EXPECT_NE(plate.out.find("plate-controlled"), std::string::npos) << plate.out;
  EXPECT_EQ(run("bench --case point --steps 10").status, 2);
  EXPECT_EQ(run("bench --case point --window-s 0").status, 2);
  const Result misplaced = run("bench --case bed --window-s 1");
  EXPECT_EQ(misplaced.status, 2);
  EXPECT_NE(misplaced.out.find("options of --case point"), std::string::npos) << misplaced.out;
  fs::remove_all(dir);
}

TEST(Cli, FramePrintsTheScriptInterfaceAndWritesMeshes) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_frame_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Result r = run("frame --lx-mm 6 --ly-mm 3 --lz-mm 20 --spacing-mm 1 --seed 4 --samples 200000 --json --vtk " +
                       (dir / "f.vtk").string() + " --stl " + (dir / "f.stl").string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  for (const char* key : {"cells", "struts", "strut_length_mm", "V_mm3", "V_F_mm3", "V_F_stderr_mm3", "D_mm",
                          "mean_Vp_mm3", "std_Vp_mm3"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["cells"], 360);
  EXPECT_EQ(j["V_mm3"].get<double>(), 360.0);
  EXPECT_NEAR(j["D_mm"].get<double>(), 1.22, 0.02);
  EXPECT_GT(fs::file_size(dir / "f.vtk"), 1000u);
  EXPECT_GT(fs::file_size(dir / "f.stl"), 1000u);
  fs::remove_all(dir);
}

TEST(Cli, FrameRejectsBadOptions) {
  const Result a = run("frame --ly-mm 2");
  EXPECT_EQ(a.status, 2);
  EXPECT_NE(a.out.find("at least three cells along y"), std::string::npos) << a.out;
  const Result b = run("frame --spacing-mm one");
  EXPECT_EQ(b.status, 2);
  EXPECT_NE(b.out.find("--spacing-mm expects a finite number"), std::string::npos) << b.out;
  const Result c = run("frame --periodic");
  EXPECT_EQ(c.status, 2);
  EXPECT_NE(c.out.find("unknown option '--periodic'"), std::string::npos) << c.out;
  const Result d = run("frame --samples 10");
  EXPECT_EQ(d.status, 2);
  EXPECT_NE(d.out.find("--samples must lie in"), std::string::npos) << d.out;
}

// `poreflow clogstats` (docs/experiment.md, "Clog statistics"): the hand-made sequence of
// test_clog_statistics AvalancheSegmentationIsExact, through a file and through stdin.
TEST(Cli, ClogstatsCountsAHandMadeSequence) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_clog_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "exits.json") << R"({"exit_times": [1.0, 1.125, 1.25, 3.25, 3.375, 4.875, 5.0, 5.125, 5.25, 8.25],
    "t_c": 0.5, "t_start_s": 0, "t_end_s": 12.25})";
  const Result r = run("clogstats " + (dir / "exits.json").string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"n_exits",
                          "n_clogs",
                          "clog_durations_s",
                          "avalanche_sizes",
                          "censored_clog_s",
                          "alpha",
                          "alpha_ci",
                          "x_min_s",
                          "n_tail",
                          "mean_avalanche_size",
                          "state",
                          "t_c_s",
                          "t_c_automatic",
                          "first_avalanche_size",
                          "last_avalanche_size",
                          "mean_clog_s",
                          "ks_distance",
                          "gof_p_value",
                          "p_alpha_gt_1",
                          "state_certain",
                          "alpha_at_half_t_c",
                          "alpha_at_double_t_c",
                          "lead_in_s"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["n_exits"], 10);
  EXPECT_EQ(j["n_clogs"], 3);
  EXPECT_EQ(j["clog_durations_s"], nlohmann::json({2.0, 1.5, 3.0}));
  EXPECT_EQ(j["avalanche_sizes"], nlohmann::json({2, 4, 1}));
  EXPECT_EQ(j["first_avalanche_size"], 3);
  EXPECT_EQ(j["last_avalanche_size"], 0);
  EXPECT_EQ(j["censored_clog_s"], 4.0);
  EXPECT_EQ(j["lead_in_s"], 1.0);
  EXPECT_EQ(j["t_c_s"], 0.5);
  EXPECT_EQ(j["t_c_automatic"], false);
  EXPECT_TRUE(j["alpha"].is_null());  // 3 clogs: too few for a tail fit
  EXPECT_EQ(j["state"], "undecided");
  // --t-c-s overrides the file's t_c; stdin as "-"; the human summary without --json.
  const Result s = run("clogstats - --t-c-s 2.5 --json < " + (dir / "exits.json").string());
  ASSERT_EQ(s.status, 0) << s.out;
  const auto k = nlohmann::json::parse(s.out);
  EXPECT_EQ(k["n_clogs"], 1);
  EXPECT_EQ(k["avalanche_sizes"], nlohmann::json({1}));
  EXPECT_EQ(k["first_avalanche_size"], 9);
  const Result h = run("clogstats " + (dir / "exits.json").string());
  ASSERT_EQ(h.status, 0) << h.out;
  EXPECT_NE(h.out.find("state               undecided"), std::string::npos) << h.out;
  fs::remove_all(dir);
}

TEST(Cli, ClogstatsRejectsBadInputWithStatus2) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_clogbad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "broken.json") << "{\"exit_times\": [1, 2,";
  const Result a = run("clogstats " + (dir / "broken.json").string() + " --json");
  EXPECT_EQ(a.status, 2);
  EXPECT_NE(a.out.find("poreflow clogstats: " + (dir / "broken.json").string() + ": malformed JSON at byte"),
            std::string::npos)
      << a.out;
  std::ofstream(dir / "typo.json") << R"({"exit_times": [1, 2], "t_end": 5})";
  const Result b = run("clogstats " + (dir / "typo.json").string() + " --json");
  EXPECT_EQ(b.status, 2);
  EXPECT_NE(b.out.find("unknown key 't_end'"), std::string::npos) << b.out;
  std::ofstream(dir / "unsorted.json") << R"({"exit_times": [1, 3, 2]})";
  const Result c = run("clogstats " + (dir / "unsorted.json").string());
  EXPECT_EQ(c.status, 2);
  EXPECT_NE(c.out.find("exit_times[2] = 2 is before exit_times[1] = 3"), std::string::npos) << c.out;
  const Result d = run("clogstats " + (dir / "unsorted.json").string() + " --bootstrap many");
  EXPECT_EQ(d.status, 2);
  EXPECT_NE(d.out.find("--bootstrap expects an integer, got 'many'"), std::string::npos) << d.out;
  std::ofstream(dir / "tc.json") << R"({"exit_times": [1, 2], "t_c": -1})";
  const Result f = run("clogstats " + (dir / "tc.json").string());
  EXPECT_EQ(f.status, 2);
  EXPECT_NE(f.out.find("clog threshold t_c) must be finite and > 0 (got -1)"), std::string::npos) << f.out;
  const Result e = run("clogstats " + (dir / "missing.json").string());
  EXPECT_EQ(e.status, 2);
  EXPECT_NE(e.out.find("cannot read"), std::string::npos) << e.out;
  // No exit and no window: nothing to analyse. No exit in a given window: an observation.
  std::ofstream(dir / "none.json") << R"({"exit_times": []})";
  const Result g = run("clogstats " + (dir / "none.json").string());
  EXPECT_EQ(g.status, 2);
  EXPECT_NE(g.out.find("exit_times is empty"), std::string::npos) << g.out;
  std::ofstream(dir / "window.json") << R"({"exit_times": [], "t_start_s": 0, "t_end_s": 2, "arrested": true})";
  const Result w = run("clogstats " + (dir / "window.json").string() + " --json");
  ASSERT_EQ(w.status, 0) << w.out;
  const auto k = nlohmann::json::parse(w.out);
  EXPECT_EQ(k["n_exits"], 0);
  EXPECT_EQ(k["state"], "clogged");
  EXPECT_EQ(run("clogstats " + (dir / "window.json").string()).status, 0);
  fs::remove_all(dir);
}

TEST(Cli, RunPlanSizesTheJobAndRunRefusesBadJobs) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_run_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto write = [&](const char* name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  // --plan: the paper's default job at D/dp 4.5, sized from the lattice without building the
  // frame. Its D lies within 1% of the built frame's (poreflow frame, the same lattice and seed).
  const Result plan = run("run " + write("job.json", R"({"D_over_dp": 4.5})") + " --plan");
  ASSERT_EQ(plan.status, 0) << plan.out;
  const auto j = nlohmann::json::parse(plan.out.substr(plan.out.find('{')));
  EXPECT_EQ(j["cells"], 360);
  const Result frame = run("frame --periodic-y --samples 200000 --json");
  ASSERT_EQ(frame.status, 0) << frame.out;
  const auto built = nlohmann::json::parse(frame.out.substr(frame.out.find('{')));
  EXPECT_NEAR(j["D_mm_estimate"].get<double>() / built["D_mm"].get<double>(), 1.0, 0.01);
  const double dp = j["dp_mm_estimate"].get<double>();
  EXPECT_NEAR(dp, j["D_mm_estimate"].get<double>() / 4.5, 1e-12);
  // N = 0.58 (pores N_D pi D^3 / 6 + the 6 x 3 x 20 mm bed) / (pi dp^3 / 6): ~39,000 spheres.
  const double D = j["D_mm_estimate"].get<double>();
  const double expected =
      0.58 * (360 * 3.14159265358979 * D * D * D / 6.0 + 360.0) / (3.14159265358979 * dp * dp * dp / 6.0);
  EXPECT_NEAR(j["particles_estimate"].get<double>(), expected, 1.0);
  EXPECT_NEAR(j["steps_per_simulated_s"].get<double>() * j["dt_s"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["window_steps"].get<double>() * j["dt_s"].get<double>(), 2.0, 1e-9);  // the default window
  EXPECT_EQ(j["spec_hash"].get<std::string>().size(), 16u);
  // Bad jobs exit 2 with the problem named; nothing is written.
  const Result broken = run("run " + write("broken.json", R"({"D_over_dp": 4.5,)") + " --out " + (dir / "o1").string());
  EXPECT_EQ(broken.status, 2);
  EXPECT_NE(broken.out.find("malformed JSON"), std::string::npos) << broken.out;
  const Result unknown =
      run("run " + write("unknown.json", R"({"D_over_dp": 4.5, "mu": 0.2})") + " --out " + (dir / "o2").string());
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.out.find("mu: unknown field"), std::string::npos) << unknown.out;
  const Result negative = run("run " + write("negative.json", R"({"D_over_dp": -4})"));
  EXPECT_EQ(negative.status, 2);
  EXPECT_NE(negative.out.find("D_over_dp: must be >= 1.5"), std::string::npos) << negative.out;
  EXPECT_FALSE(fs::exists(dir / "o1"));
  EXPECT_FALSE(fs::exists(dir / "o2"));
  const Result no_ckpt = run("run " + (dir / "job.json").string() + " --resume --out " + (dir / "o3").string());
  EXPECT_EQ(no_ckpt.status, 2);
  EXPECT_NE(no_ckpt.out.find("no job directory"), std::string::npos) << no_ckpt.out;
  EXPECT_FALSE(fs::exists(dir / "o3"));  // a refused resume creates nothing
  fs::remove_all(dir);
}

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

// What a scheduler acts on: input refused before any work exits 2 and names the problem.
TEST(Cli, RunExitCodesForInputARefusedDirectoryAndTheLargestBox) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_codes_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto write = [&](const char* name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const Result overflow = run("run " + write("huge.json", R"({"D_over_dp": 1e400})") + " --plan");
  EXPECT_EQ(overflow.status, 2) << overflow.out;
  EXPECT_NE(overflow.out.find("malformed JSON"), std::string::npos) << overflow.out;
  const Result directory = run("run " + dir.string() + " --plan");
  EXPECT_EQ(directory.status, 2) << directory.out;
  EXPECT_NE(directory.out.find("is a directory"), std::string::npos) << directory.out;
  const Result twice = run("run " + write("twice.json", R"({"D_over_dp": 4, "D_over_dp": 5})") + " --plan");
  EXPECT_EQ(twice.status, 2);
  EXPECT_NE(twice.out.find("appears twice"), std::string::npos) << twice.out;
  // The largest box the schema admits is refused at once by the frame's cell cap (the command
  // runs under `timeout`: a build of it would take minutes and gigabytes).
  const Result largest =
      run("run " +
          write("largest.json", R"({"D_over_dp": 12, "Lx_mm": 60, "Ly_mm": 60, "Lz_mm": 100, "bed_height_mm": 200})") +
          " --plan");
  EXPECT_EQ(largest.status, 2) << largest.out;
  EXPECT_NE(largest.out.find("360000 cells"), std::string::npos) << largest.out;
  // Under the cell cap but past the particle cap: refused from the lattice, nothing built.
  const Result many = run("run " + write("many.json", R"({"D_over_dp": 12, "Lx_mm": 40, "Ly_mm": 20, "Lz_mm": 40})") +
                          " --out " + (dir / "many").string());
  EXPECT_EQ(many.status, 2) << many.out;
  EXPECT_NE(many.out.find("spheres"), std::string::npos) << many.out;
  EXPECT_FALSE(fs::exists(dir / "many" / "job.json"));
  // --help and --version answer on stdout with status 0.
  const Result help = run("run --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("75 stopped"), std::string::npos) << help.out;
  const Result version = run("--version");
  EXPECT_EQ(version.status, 0);
  EXPECT_NE(version.out.find("poreflow 0."), std::string::npos) << version.out;
  const Result none = run("");
  EXPECT_EQ(none.status, 2);
  const Result unknown = run("fly");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.out.find("unknown command 'fly'"), std::string::npos);
  fs::remove_all(dir);
}

// `poreflow run --fills DIR`: the first job keeps its settled fill there, a second of the same
// fill (a shorter window) starts from it and says so in its provenance, with the first's exits.
TEST(Cli, RunKeepsItsFillAndASecondJobOfItStartsFromIt) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_fills_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string fills = (dir / "fills").string();
  std::ofstream(dir / "a.json") << R"({"D_over_dp": 2, "Lz_mm": 3, "bed_height_mm": 2, "window": {"t_max_s": 0.06}})";
  std::ofstream(dir / "b.json") << R"({"D_over_dp": 2, "Lz_mm": 3, "bed_height_mm": 2, "window": {"t_max_s": 0.04}})";
  const Result a =
      run("run " + (dir / "a.json").string() + " --out " + (dir / "a").string() + " --quiet --fills " + fills);
  ASSERT_EQ(a.status, 0) << a.out;
  const Result b =
      run("run " + (dir / "b.json").string() + " --out " + (dir / "b").string() + " --quiet --fills " + fills);
  ASSERT_EQ(b.status, 0) << b.out;
  const nlohmann::json ra = nlohmann::json::parse(slurp(dir / "a" / "result.json"));
  const nlohmann::json rb = nlohmann::json::parse(slurp(dir / "b" / "result.json"));
  EXPECT_TRUE(fs::exists(fs::path(fills) / (ra["fill"]["fill_hash"].get<std::string>() + ".pffill")));
  EXPECT_FALSE(ra["provenance"].contains("fill_reused"));
  EXPECT_EQ(rb["provenance"]["fill_reused"]["spec_hash"], ra["spec_hash"]);
  const auto ta = nlohmann::json::parse(slurp(dir / "a" / "series.json"))["exit_times_s"];
  const auto tb = nlohmann::json::parse(slurp(dir / "b" / "series.json"))["exit_times_s"];
  ASSERT_GT(tb.size(), 0u);
  ASSERT_LE(tb.size(), ta.size());
  for (std::size_t k = 0; k < tb.size(); ++k) EXPECT_EQ(tb[k], ta[k]) << "exit " << k;
  const Result empty = run("run " + (dir / "b.json").string() + " --fills \"\"");
  EXPECT_EQ(empty.status, 2) << empty.out;
  EXPECT_NE(empty.out.find("--fills must name a directory"), std::string::npos) << empty.out;
  fs::remove_all(dir);
}

// The job directory: a second run into it is refused at once; a run (or a resume) of another
// job is refused naming the fields that differ, and leaves every file as it was.
TEST(Cli, RunRefusesABusyOrForeignJobDirectoryAndChangesNothing) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_dir_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "out");
  std::ofstream(dir / "a.json") << R"({"D_over_dp": 3.5, "Lz_mm": 3, "bed_height_mm": 2})";
  std::ofstream(dir / "b.json") << R"({"D_over_dp": 3.5, "Lz_mm": 3, "bed_height_mm": 2, "mu_s": 0.4})";
  const fs::path out = dir / "out";
  {
    poreflow::jobdir::JobDirectory held(out);  // as another run would hold it
    const Result busy = run("run " + (dir / "a.json").string() + " --out " + out.string());
    EXPECT_EQ(busy.status, 2) << busy.out;
    EXPECT_NE(busy.out.find("in use by another run"), std::string::npos) << busy.out;
    EXPECT_FALSE(fs::exists(out / "job.json"));
    // Written while holding it, as a run of job a leaves them.
    held.writeJob(poreflow::engine::experiment::parseJobSpec(nlohmann::json::parse(slurp(dir / "a.json"))));
    held.writeCheckpoint("not read: the refusal comes first");
  }
  const std::string job_before = slurp(out / "job.json"), ckpt_before = slurp(out / "checkpoint.pfjob");
  for (const char* mode : {"", " --resume"}) {
    const Result other = run("run " + (dir / "b.json").string() + " --out " + out.string() + mode);
    EXPECT_EQ(other.status, 2) << other.out;
    EXPECT_NE(other.out.find("holds another job's files (it differs in mu_s)"), std::string::npos) << other.out;
    EXPECT_EQ(slurp(out / "job.json"), job_before);
    EXPECT_EQ(slurp(out / "checkpoint.pfjob"), ckpt_before);
    EXPECT_FALSE(fs::exists(out / "result.json"));
  }
  // A resume of the right job from a damaged checkpoint: refused by name, nothing changed.
  const Result damaged = run("run " + (dir / "a.json").string() + " --out " + out.string() + " --resume");
  EXPECT_EQ(damaged.status, 2) << damaged.out;
  EXPECT_NE(damaged.out.find("checkpoint.pfjob"), std::string::npos) << damaged.out;
  EXPECT_EQ(slurp(out / "job.json"), job_before);
  EXPECT_EQ(slurp(out / "checkpoint.pfjob"), ckpt_before);
  fs::remove_all(dir);
}

// Every command answers --help on stdout with its usage and status 0, and names its units.
TEST(Cli, EveryCommandHasHelp) {
  for (const char* command :
       {"sim", "bench", "frame", "run", "clogstats", "submit", "status", "diagram", "froude", "cancel", "retry"}) {
    const Result r = run(std::string(command) + " --help");
    EXPECT_EQ(r.status, 0) << command << ": " << r.out;
    EXPECT_EQ(r.out.rfind(std::string("usage: poreflow ") + command, 0), 0u) << r.out;
    EXPECT_NE(r.out.find("Exit status"), std::string::npos) << command;
  }
  EXPECT_NE(run("sim --help").out.find("metres"), std::string::npos);
  EXPECT_NE(run("frame --help").out.find("mm"), std::string::npos);
}

// The mesh for LIGGGHTS: --mesh-segments sides per strut half, octahedral nodes subdivided
// --node-levels times, and --wrap-y moving every triangle's centroid into [0, Ly).
TEST(Cli, FrameWritesTheMeshLiggghtsReads) {
  const fs::path dir = fs::temp_directory_path() / ("poreflow_cli_mesh_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Result r =
      run("frame --lz-mm 5 --periodic-y --samples 1000 --json --mesh-segments 6 --node-levels 0 --wrap-y --stl " +
          (dir / "f.stl").string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  EXPECT_EQ(j["triangles"], 2 * 2 * 6 * j["struts"].get<int>() + 8 * j["nodes"].get<int>());
  std::istringstream stl(slurp(dir / "f.stl"));
  std::string word;
  std::vector<double> y;
  std::size_t outside = 0;
  while (stl >> word)
    if (word == "vertex") {
      double vx, vy, vz;
      stl >> vx >> vy >> vz;
      y.push_back(vy);
      if (y.size() == 3) {
        const double c = (y[0] + y[1] + y[2]) / 3.0;
        outside += c < 0.0 || c >= 3e-3;
        y.clear();
      }
    }
  EXPECT_EQ(outside, 0u);
  EXPECT_NE(run("frame --mesh-segments 2").out.find("--mesh-segments must lie in [3, 64]"), std::string::npos);
  fs::remove_all(dir);
}
