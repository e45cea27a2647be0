// poreflowd end to end: a real daemon process on loopback, a real SQLite file, real jobs of the
// engine (D/dp ~ 2 under a 2 mm bed: ~430 spheres, arrested within ~0.1 s of flow, a few
// seconds each), stopped with SIGTERM and killed with SIGKILL.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <functional>
#include <mutex>
#include <random>
#include <set>

#include "engine/experiment/JobSpec.hpp"
#include "orchestrator/store/Database.hpp"
#include "tests/integration/DaemonProcess.hpp"

using namespace poreflow;
using poreflow::testing::body;
using poreflow::testing::connectFrom;
using poreflow::testing::DaemonProcess;
using poreflow::testing::scalar;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

const json kBase = json::parse(R"({"Lz_mm": 3, "bed_height_mm": 2, "window": {"t_max_s": 0.3, "arrest_s": 0.02}})");

fs::path scratch() {
  const fs::path p = fs::temp_directory_path() / ("poreflowd-" + std::to_string(::getpid()) + "-" +
                                                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(p);
  return p;
}

json sweep(const std::string& name, std::vector<double> d_over_dp) {
  return {{"name", name}, {"base", kBase}, {"grid", {{"D_over_dp", d_over_dp}}}};
}

bool waitFor(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return done();
}

std::string jobState(const DaemonProcess& d, std::int64_t id) {
  return body(d.client().Get("/api/v1/jobs/" + std::to_string(id)))["state"];
}

}  // namespace

TEST(Daemon, ASweepRunsToResultsWithProgressOnTheWay) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data, {"--progress-every", "0.1"});
  auto c = d.client();
  // The dry run says what it would cost and stores nothing.
  json dry = sweep("tiny", {2.0, 2.2});
  dry["dry_run"] = true;
  auto r = c.Post("/api/v1/sweeps", dry.dump(), "application/json");
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(body(r)["jobs"], 2);
  EXPECT_GT(body(r)["planned_particle_steps"].get<double>(), 1e6);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM sweeps"), 0);

  r = c.Post("/api/v1/sweeps", sweep("tiny", {2.0, 2.2}).dump(), "application/json");
  ASSERT_EQ(r->status, 201) << r->body;
  const json submitted = body(r);
  ASSERT_EQ(submitted["job_ids"].size(), 2u);
  const std::int64_t first = submitted["job_ids"][0], sweep_id = submitted["sweep_id"];
  // Progress while it runs: a phase, and the counts never go down.
  std::set<std::string> phases;
  std::uint64_t exits_seen = 0;
  ASSERT_TRUE(waitFor(
      [&] {
        const json j = body(c.Get("/api/v1/jobs/" + std::to_string(first)));
        if (j["progress"].is_object()) {
          phases.insert(j["progress"]["phase"].get<std::string>());
          const auto exits = j["progress"].value("exits", std::uint64_t{0});
          EXPECT_GE(exits, exits_seen);
          exits_seen = exits;
        }
        return j["state"] == "done";
      },
      120))
      << d.log();
  EXPECT_TRUE(phases.contains("flowing") || phases.contains("filling") || phases.contains("settling")) << d.log();
  ASSERT_TRUE(waitFor([&] { return jobState(d, submitted["job_ids"][1]) == "done"; }, 120)) << d.log();

  // The results: the document, the series, the scalar row, the sweep's counts.
  const json job = body(c.Get("/api/v1/jobs/" + std::to_string(first)));
  EXPECT_EQ(job["result"]["state"], "clogged");  // D/dp = 2 arrests
  EXPECT_EQ(job["attempts"].size(), 1u);
  EXPECT_EQ(job["attempts"][0]["outcome"], "done");
  const json result = body(c.Get("/api/v1/jobs/" + std::to_string(first) + "/result"));
  EXPECT_EQ(result["spec_hash"], job["spec_hash"]);
  EXPECT_EQ(result["clogs"]["n_clogs"], job["result"]["n_clogs"]);
  const json series = body(c.Get("/api/v1/jobs/" + std::to_string(first) + "/series"));
  EXPECT_EQ(series["exit_times_s"].size(), result["exits"]["count"].get<std::size_t>());
  const json s = body(c.Get("/api/v1/sweeps/" + std::to_string(sweep_id)));
  EXPECT_EQ(s["counts"]["done"], 2);
  EXPECT_EQ(s["finished"], 2);
  EXPECT_GT(s["particle_steps_per_s"].get<double>(), 0.0);
  EXPECT_EQ(body(c.Get("/api/v1/sweeps"))["sweeps"].size(), 1u);
  EXPECT_EQ(body(c.Get("/api/v1/jobs?sweep=" + std::to_string(sweep_id) + "&state=done"))["jobs"].size(), 2u);
  // Axis ranges, inclusive at both ends.
  const json narrow = body(c.Get("/api/v1/jobs?D_over_dp_min=2.1&D_over_dp_max=2.2"));
  ASSERT_EQ(narrow["jobs"].size(), 1u);
  EXPECT_EQ(narrow["jobs"][0]["D_over_dp"], 2.2);
  EXPECT_EQ(body(c.Get("/api/v1/jobs?D_over_dp_max=2.0&mu_s_min=0.3&mu_s_max=0.3"))["jobs"].size(), 1u);
  EXPECT_EQ(body(c.Get("/api/v1/jobs?D_over_dp_min=3"))["jobs"].size(), 0u);
  EXPECT_EQ(body(c.Get("/api/v1/jobs?D_over_dp_min=3&D_over_dp_max=2"))["field"], "D_over_dp_min");

  // The phase diagram: one cell per point, each the state and clogs of its job's result (one
  // replica: the pooled refit is that run's fit); Fr_m over the continuous results only.
  const json diagram = body(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s&sweep=" + std::to_string(sweep_id)));
  ASSERT_EQ(diagram["cells"].size(), 2u) << diagram.dump();
  EXPECT_EQ(diagram["fixed"]["e"], 0.6);
  for (const json& cell : diagram["cells"]) {
    ASSERT_EQ(cell["job_ids"].size(), 1u);
    const json doc = body(c.Get("/api/v1/jobs/" + std::to_string(cell["job_ids"][0].get<std::int64_t>()) + "/result"));
    EXPECT_EQ(cell["state"], doc["state"]);
    EXPECT_EQ(cell["n_clogs"], doc["clogs"]["n_clogs"]);
    EXPECT_EQ(cell["alpha"], doc["clogs"]["alpha"]);
    EXPECT_EQ(cell["D_over_dp"], doc["spec"]["D_over_dp"]);
    EXPECT_EQ(cell["replicas"], 1);
    EXPECT_EQ(cell["pending"], 0);
  }
  const json froude = body(c.Get("/api/v1/froude?sweep=" + std::to_string(sweep_id)));
  for (const json& p : froude["points"])
    EXPECT_EQ(body(c.Get("/api/v1/jobs/" + std::to_string(p["job_id"].get<std::int64_t>())))["result"]["state"],
              "continuous");
  EXPECT_EQ(froude["paper"]["chi"], 8.72);
  EXPECT_EQ(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=D_over_dp")->status, 400);
  EXPECT_EQ(body(c.Get("/api/v1/phase-diagram?x=mu_s&y=e"))["field"], "D_over_dp");
  EXPECT_EQ(body(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s&mu=0.3"))["field"], "mu");
  EXPECT_EQ(body(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s&e=nan"))["field"], "e");
  EXPECT_EQ(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s&e=0.9")->status, 200);
  EXPECT_TRUE(body(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s&e=0.9"))["cells"].empty());

  // The same points again: one more sweep, no more jobs; their results serve it.
  r = c.Post("/api/v1/sweeps", sweep("again", {2.2, 2.0}).dump(), "application/json");
  ASSERT_EQ(r->status, 201);
  EXPECT_EQ(body(r)["reused"], 2);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM jobs"), 2);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM results"), 2);

  // A sweep of model switches at the same points is other jobs of another setup, kept out of the
  // study's diagram and Froude plot (the setup with the most jobs here) unless it is asked for,
  // by its sweep or by its setup.
  json switched = sweep("switched", {2.0});
  switched["base"]["model"] = {{"rolling_guard", false}};
  r = c.Post("/api/v1/sweeps", switched.dump(), "application/json");
  ASSERT_EQ(r->status, 201) << r->body;
  const std::int64_t switched_sweep = body(r)["sweep_id"], switched_job = body(r)["job_ids"][0];
  EXPECT_EQ(body(r)["reused"], 0);
  const json study = body(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s"));
  EXPECT_EQ(study["cells"], diagram["cells"]);
  EXPECT_EQ(study["setup"], diagram["setup"]);
  ASSERT_EQ(study["setups"].size(), 2u);
  EXPECT_EQ(study["setups"][1]["differences"][2]["field"], "model");
  const std::string by_setup =
      "/api/v1/phase-diagram?x=D_over_dp&y=mu_s&setup=" + study["setups"][1]["hash"].get<std::string>();
  EXPECT_EQ(body(c.Get(by_setup))["cells"][0]["job_ids"], json::array({switched_job}));
  EXPECT_EQ(body(c.Get("/api/v1/phase-diagram?setup=ABC"))["field"], "setup");
  const json own = body(c.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s&sweep=" + std::to_string(switched_sweep)));
  ASSERT_EQ(own["cells"].size(), 1u);
  EXPECT_EQ(own["cells"][0]["job_ids"], json::array({switched_job}));
  // (The switched job never finishes here: tests/unit/test_phase_diagram.cpp checks the Froude
  // plot's filter on finished results.)
  EXPECT_EQ(c.Post("/api/v1/sweeps/" + std::to_string(switched_sweep) + "/cancel", "", "application/json")->status,
            200);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM jobs WHERE state = 'done'"), 2);
  // The store holds each file's path and the hash of its bytes.
  {
    store::Database db((data / "poreflow.sqlite").string(), store::Database::Mode::ReadOnly);
    auto q = db.prepare(
        "SELECT j.checkpoint_path, j.checkpoint_hash, r.result_path, r.result_hash, r.series_path, "
        "r.series_hash FROM jobs j JOIN results r ON r.job_id = j.id");
    int rows = 0;
    while (q.step()) {
      ++rows;
      for (int k = 0; k < 6; k += 2)
        EXPECT_EQ(q.getText(k + 1), engine::experiment::fnv1a64Hex(DaemonProcess::slurp(data / q.getText(k))))
            << q.getText(k);
    }
    EXPECT_EQ(rows, 2);
  }
  fs::remove_all(data.parent_path());
}

// Every bad request gets a 4xx JSON answer naming the problem; the daemon keeps serving and the
// database is unchanged.
TEST(Daemon, BadRequestsAreRefusedByNameAndChangeNothing) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data);
  auto c = d.client();
  ASSERT_EQ(c.Post("/api/v1/sweeps", sweep("kept", {2.0}).dump(), "application/json")->status, 201);
  const auto before =
      std::make_tuple(scalar(data, "SELECT COUNT(*) FROM sweeps"), scalar(data, "SELECT COUNT(*) FROM jobs"),
                      scalar(data, "SELECT COUNT(*) FROM sweep_jobs"));
  struct Case {
    std::string what, body;
    int status;
    std::string needle;
  };
  json negative = sweep("bad", {2.0, -1.0});
  json unknown_base = sweep("bad", {2.0});
  unknown_base["base"]["threads"] = 2;
  json huge_grid = sweep("bad", {});
  std::vector<double> many(101);
  for (std::size_t k = 0; k < many.size(); ++k) many[k] = 2.0 + 0.01 * static_cast<double>(k);
  huge_grid["grid"] = {{"D_over_dp", many}, {"mu_s", many}};
  json empty_list = sweep("bad", {});
  json wrong_type = sweep("bad", {2.0});
  wrong_type["replicas"] = "three";
  json unknown_top = sweep("bad", {2.0});
  unknown_top["priorty"] = 3;
  json bad_axis = sweep("bad", {2.0});
  bad_axis["grid"]["Ly_mm"] = {3};
  std::string deep(100000, '[');
  const std::vector<Case> cases = {
      {"malformed", "{\"name\": ", 400, "malformed JSON"},
      {"NaN", R"({"name": "x", "grid": {"D_over_dp": [NaN]}})", 400, "malformed JSON"},
      {"1e400", R"({"name": "x", "grid": {"D_over_dp": [1e400]}})", 400, "malformed JSON"},
      {"1e-400", R"({"name": "x", "grid": {"D_over_dp": [4]}, "base": {"mu_s": 1e-400}})", 400,
       "too small for a double"},
      {"a value listed twice", R"({"name": "x", "grid": {"D_over_dp": [4], "mu_s": [0.3, 0.2, 0.30000000000000004]}})",
       400, "grid.mu_s[2]: 0.3 is listed already, as grid.mu_s[0]"},
      {"duplicate keys", R"({"name": "x", "name": "y"})", 400, "appears twice"},
      {"deep nesting", deep, 400, "nested"},
      {"not an object", "[1, 2]", 400, "must be a JSON object"},
      {"empty name", R"({"name": ""})", 400, "name: needs at least 1 characters"},
      {"replica seeds past the schema's",
       R"({"name": "x", "base": {"D_over_dp": 4, "seeds": {"packing": 4294967295}}, "replicas": 2})", 400,
       "seeds.packing"},
      {"negative D/dp", negative.dump(), 400, "D_over_dp"},
      {"unknown base field", unknown_base.dump(), 400, "threads"},
      {"huge grid", huge_grid.dump(), 400, "more than 10000 jobs"},
      {"empty list", empty_list.dump(), 400, "grid.D_over_dp: needs at least 1 items"},
      {"wrong type", wrong_type.dump(), 400, "replicas"},
      {"unknown field", unknown_top.dump(), 400, "priorty: unknown field"},
      {"unknown axis", bad_axis.dump(), 400, "grid.Ly_mm: unknown field"},
      {"oversized", "{\"name\": \"" + std::string(2 << 20, 'x') + "\"}", 413, "larger than"},
  };
  for (const Case& k : cases) {
    const auto r = c.Post("/api/v1/sweeps", k.body, "application/json");
    ASSERT_TRUE(r) << k.what;
    EXPECT_EQ(r->status, k.status) << k.what << ": " << r->body.substr(0, 300);
    const json e = json::parse(r->body, nullptr, false);
    ASSERT_TRUE(e.is_object() && e.contains("error")) << k.what << ": " << r->body.substr(0, 300);
    EXPECT_NE(e["error"].get<std::string>().find(k.needle), std::string::npos) << k.what << ": " << e["error"];
  }
  // The field is named where there is one.
  EXPECT_EQ(body(c.Post("/api/v1/sweeps", negative.dump(), "application/json"))["field"], "base.D_over_dp");
  EXPECT_EQ(body(c.Post("/api/v1/sweeps", wrong_type.dump(), "application/json"))["field"], "replicas");
  // Unknown ids, bad queries and paths.
  EXPECT_EQ(c.Get("/api/v1/jobs/999999")->status, 404);
  EXPECT_EQ(c.Get("/api/v1/jobs/99999999999999999999999")->status, 404);
  EXPECT_EQ(c.Get("/api/v1/jobs/999/result")->status, 404);
  EXPECT_EQ(c.Get("/api/v1/sweeps/42")->status, 404);
  EXPECT_EQ(c.Post("/api/v1/jobs/999/cancel", "", "application/json")->status, 404);
  EXPECT_EQ(c.Get("/api/v1/jobs?limit=abc")->status, 400);
  EXPECT_EQ(c.Get("/api/v1/jobs?state=sleeping")->status, 400);
  EXPECT_EQ(c.Get("/api/v1/../../etc/passwd")->status, 404);
  EXPECT_EQ(c.Get("/api/v1/jobs/1/../../../poreflow.sqlite")->status, 404);
  EXPECT_EQ(c.Post("/api/v1/jobs/1/retry", R"({"fresh": "yes"})", "application/json")->status, 400);
  // A half-sent request holds one connection, not the daemon.
  const int sock = connectFrom(d.port());
  const std::string partial = "POST /api/v1/sweeps HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{\"na";
  ASSERT_EQ(::send(sock, partial.data(), partial.size(), 0), static_cast<ssize_t>(partial.size()));
  EXPECT_EQ(c.Get("/api/v1/healthz")->status, 200);
  ::close(sock);

  EXPECT_EQ(std::make_tuple(scalar(data, "SELECT COUNT(*) FROM sweeps"), scalar(data, "SELECT COUNT(*) FROM jobs"),
                            scalar(data, "SELECT COUNT(*) FROM sweep_jobs")),
            before);
  EXPECT_EQ(c.Get("/api/v1/healthz")->status, 200);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// With a token, every mutation needs it; reads do not.
TEST(Daemon, ATokenGuardsEveryMutation) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data, {"--token", "s3cret"});
  auto c = d.client();
  const std::string s = sweep("t", {2.0}).dump();
  EXPECT_EQ(c.Post("/api/v1/sweeps", s, "application/json")->status, 401);
  EXPECT_EQ(c.Post("/api/v1/sweeps", {{"Authorization", "Bearer wrong"}}, s, "application/json")->status, 401);
  EXPECT_EQ(c.Post("/api/v1/sweeps", {{"Authorization", "Bearer s3cret"}}, s, "application/json")->status, 201);
  EXPECT_EQ(c.Post("/api/v1/jobs/1/cancel", "", "application/json")->status, 401);
  EXPECT_EQ(c.Post("/api/v1/sweeps/1/cancel", "", "application/json")->status, 401);
  EXPECT_EQ(c.Get("/api/v1/jobs/1")->status, 200);
  EXPECT_EQ(body(c.Post("/api/v1/sweeps", s, "application/json"))["field"], "Authorization");
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// A cancel stops a running job at its next step boundary, keeping its checkpoint; a retry
// resumes it from there to its result.
TEST(Daemon, CancelStopsARunningJobAndRetryFinishesIt) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data, {"--checkpoint-every", "0.5"});
  auto c = d.client();
  json long_job = sweep("long", {2.0});
  // No arrest: the full window, long enough (several seconds of wall time) for the cancel to
  // find the job still flowing; 0.4 s of flow took under 5 s once the engine got faster.
  long_job["base"]["window"] = {{"t_max_s", 2.0}, {"arrest_s", 5.0}};
  const json submitted = body(c.Post("/api/v1/sweeps", long_job.dump(), "application/json"));
  const std::int64_t id = submitted["job_ids"][0];
  ASSERT_TRUE(waitFor(
      [&] {
        const json j = body(c.Get("/api/v1/jobs/" + std::to_string(id)));
        return j["progress"].is_object() && j["progress"]["phase"] == "flowing" &&
               !j["checkpoint_sim_time_s"].is_null();
      },
      60))
      << d.log();
  // Its sweep shows progress and an ETA before its only job ends: the particle-steps that job's
  // progress has counted, at most its plan.
  const json sweep_now = body(c.Get("/api/v1/sweeps/" + std::to_string(submitted["sweep_id"].get<std::int64_t>())));
  EXPECT_EQ(sweep_now["counts"]["done"], 0);
  EXPECT_GT(sweep_now["done_particle_steps"].get<double>(), 0.0) << sweep_now.dump();
  EXPECT_LE(sweep_now["done_particle_steps"].get<double>(), sweep_now["planned_particle_steps"].get<double>());
  EXPECT_TRUE(sweep_now["eta_s"].is_number()) << sweep_now.dump();
  ASSERT_EQ(c.Post("/api/v1/jobs/" + std::to_string(id) + "/cancel", "", "application/json")->status, 200);
  ASSERT_TRUE(waitFor([&] { return jobState(d, id) == "cancelled"; }, 30)) << d.log();
  EXPECT_EQ(c.Post("/api/v1/jobs/" + std::to_string(id) + "/cancel", "", "application/json")->status, 409);
  ASSERT_EQ(c.Post("/api/v1/jobs/" + std::to_string(id) + "/retry", "{}", "application/json")->status, 200);
  ASSERT_TRUE(waitFor([&] { return jobState(d, id) == "done"; }, 120)) << d.log();
  const json job = body(c.Get("/api/v1/jobs/" + std::to_string(id)));
  ASSERT_EQ(job["attempts"].size(), 2u);
  EXPECT_EQ(job["attempts"][0]["outcome"], "cancelled");
  EXPECT_EQ(job["attempts"][1]["outcome"], "done");
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// Each settled fill is kept in DIR/fills by its hash, and a later job of the same fill (here: the
// same point with a shorter window) starts from it at the release: it shows no filling or
// settling, its provenance names the job that settled the bed, and it flows out the same spheres
// at the same times. With --no-fill-reuse nothing is kept and every job fills its own bed.
TEST(Daemon, AJobOfAKeptFillStartsAtTheReleaseWithTheSameExits) {
  const fs::path root = scratch(), data = root / "data";
  DaemonProcess d(data, {"--workers", "1", "--progress-every", "0.1"});
  auto c = d.client();
  const auto runOne = [&](const std::string& name, double t_max_s) {
    json one = sweep(name, {2.0});
    one["base"]["window"]["t_max_s"] = t_max_s;
    const std::int64_t id = body(c.Post("/api/v1/sweeps", one.dump(), "application/json"))["job_ids"][0];
    std::set<std::string> phases;
    EXPECT_TRUE(waitFor(
        [&] {
          const json j = body(c.Get("/api/v1/jobs/" + std::to_string(id)));
          if (j["progress"].is_object()) phases.insert(j["progress"]["phase"].get<std::string>());
          return j["state"] == "done";
        },
        120))
        << d.log();
    return std::pair{id, phases};
  };
  const auto [first, first_phases] = runOne("settles", 0.3);
  const auto [second, second_phases] = runOne("reuses", 0.2);
  const json a = body(c.Get("/api/v1/jobs/" + std::to_string(first) + "/result"));
  const json b = body(c.Get("/api/v1/jobs/" + std::to_string(second) + "/result"));
  const std::string fill_hash = a["fill"]["fill_hash"];
  EXPECT_EQ(b["fill"], a["fill"]);
  EXPECT_FALSE(a["provenance"].contains("fill_reused"));
  EXPECT_EQ(b["provenance"]["fill_reused"]["fill_hash"], fill_hash);
  EXPECT_EQ(b["provenance"]["fill_reused"]["spec_hash"], a["spec_hash"]);
  EXPECT_FALSE(second_phases.contains("filling") || second_phases.contains("settling")) << d.log();
  std::vector<std::string> kept;
  for (const auto& e : fs::directory_iterator(data / "fills")) kept.push_back(e.path().filename().string());
  EXPECT_EQ(kept, std::vector<std::string>{fill_hash + ".pffill"});
  const auto ta = body(c.Get("/api/v1/jobs/" + std::to_string(first) + "/series"))["exit_times_s"];
  const auto tb = body(c.Get("/api/v1/jobs/" + std::to_string(second) + "/series"))["exit_times_s"];
  ASSERT_GT(tb.size(), 0u);
  ASSERT_LE(tb.size(), ta.size());
  for (std::size_t k = 0; k < tb.size(); ++k) EXPECT_EQ(tb[k], ta[k]) << "exit " << k;
  EXPECT_EQ(d.kill(SIGTERM), 0);

  const fs::path plain = root / "plain";
  DaemonProcess p(plain, {"--workers", "1", "--no-fill-reuse"});
  auto pc = p.client();
  json one = sweep("no reuse", {2.0});
  one["base"]["window"]["t_max_s"] = 0.2;
  const std::int64_t id = body(pc.Post("/api/v1/sweeps", one.dump(), "application/json"))["job_ids"][0];
  ASSERT_TRUE(waitFor([&] { return jobState(p, id) == "done"; }, 120)) << p.log();
  const json r = body(pc.Get("/api/v1/jobs/" + std::to_string(id) + "/result"));
  EXPECT_FALSE(r["provenance"].contains("fill_reused"));
  EXPECT_EQ(r["fill"], a["fill"]);
  EXPECT_FALSE(fs::exists(plain / "fills"));
  EXPECT_EQ(body(pc.Get("/api/v1/jobs/" + std::to_string(id) + "/series"))["exit_times_s"], tb);
  EXPECT_EQ(p.kill(SIGTERM), 0);
  fs::remove_all(root);
}

// The daemon killed with SIGKILL at random moments while jobs run, and started again each time:
// every job finishes, from its checkpoint, and its result is stored exactly once; the database
// passes its integrity check.
TEST(Daemon, SurvivesSigkillAndStoresEveryResultOnce) {
  const fs::path data = scratch() / "data";
  json s = sweep("crash", {2.0, 2.1, 2.2});
  s["base"]["window"] = {{"t_max_s", 0.25}, {"arrest_s", 5.0}};
  std::mt19937 rng(7);
  {
    DaemonProcess d(data, {"--checkpoint-every", "0.3"});
    ASSERT_EQ(d.client().Post("/api/v1/sweeps", s.dump(), "application/json")->status, 201);
    for (int kill = 0; kill < 3; ++kill) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1500 + rng() % 3000));
      EXPECT_EQ(d.kill(SIGKILL), 128 + SIGKILL);
      d.start();
    }
    ASSERT_TRUE(waitFor([&] { return scalar(data, "SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 3; }, 240))
        << d.log();
    EXPECT_EQ(d.kill(SIGTERM), 0);
  }
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM results"), 3);
  EXPECT_EQ(scalar(data, "SELECT COUNT(DISTINCT job_id) FROM results"), 3);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM attempts WHERE outcome = 'done'"), 3);
  EXPECT_GE(scalar(data, "SELECT COUNT(*) FROM attempts WHERE outcome = 'lost'"), 1);
  store::Database db((data / "poreflow.sqlite").string(), store::Database::Mode::ReadOnly);
  auto check = db.prepare("PRAGMA integrity_check");
  check.step();
  EXPECT_EQ(check.getText(0), "ok");
  fs::remove_all(data.parent_path());
}

// The CLI's daemon commands against a real daemon: tables for a person, JSON for a script, and
// exit status 2 when the daemon refuses, 1 when there is none.
TEST(Daemon, TheCliSubmitsWatchesAndQueries) {
  const fs::path root = scratch();
  DaemonProcess d(root / "data");
  const std::string url = " --url http://127.0.0.1:" + std::to_string(d.port());
  auto run = [&](const std::string& args) {
    const std::string cmd = std::string(POREFLOW_BINARY) + " " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    char buf[4096];
    while (std::size_t k = std::fread(buf, 1, sizeof buf, p)) out.append(buf, k);
    const int status = pclose(p);
    return std::make_pair(WEXITSTATUS(status), out);
  };
  std::ofstream(root / "sweep.json") << sweep("cli", {2.0}).dump();
  auto [dry_status, dry] = run("submit " + (root / "sweep.json").string() + " --dry-run" + url);
  EXPECT_EQ(dry_status, 0) << dry;
  EXPECT_NE(dry.find("dry run: 1 jobs"), std::string::npos) << dry;
  EXPECT_NE(dry.find("estimated wall time "), std::string::npos) << dry;
  EXPECT_NE(dry.find("the engine timed on this machine"), std::string::npos) << dry;
  auto [submit_status, submitted] = run("submit " + (root / "sweep.json").string() + url + " --json");
  ASSERT_EQ(submit_status, 0) << submitted;
  const json s = json::parse(submitted);
  const std::int64_t job = s["job_ids"][0];
  ASSERT_TRUE(waitFor([&] { return jobState(d, job) == "done"; }, 120)) << d.log();
  auto [status_status, table] = run("status " + std::to_string(s["sweep_id"].get<std::int64_t>()) + url);
  EXPECT_EQ(status_status, 0);
  EXPECT_NE(table.find("clogged"), std::string::npos) << table;
  auto [diagram_status, diagram] = run("diagram --x D_over_dp --y mu_s" + url + " --json");
  ASSERT_EQ(diagram_status, 0) << diagram;
  EXPECT_EQ(json::parse(diagram), body(d.client().Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s")));
  auto [table_status, grid] = run("diagram" + url);
  EXPECT_EQ(table_status, 0);
  EXPECT_NE(grid.find("phase diagram, D_over_dp across, mu_s down"), std::string::npos) << grid;
  const json pooled = json::parse(diagram)["setup"];
  EXPECT_NE(grid.find("setup " + pooled["hash"].get<std::string>() + ": "), std::string::npos) << grid;
  EXPECT_EQ(json::parse(run("diagram --setup " + pooled["hash"].get<std::string>() + url + " --json").second)["cells"],
            json::parse(diagram)["cells"]);
  EXPECT_EQ(run("froude" + url).first, 0);
  // Refused by the daemon (a done job cannot be retried; a bad axis): 2, with its message.
  auto [sweep_retry_status, sweep_retried] =
      run("retry --sweep " + std::to_string(s["sweep_id"].get<std::int64_t>()) + url);
  EXPECT_EQ(sweep_retry_status, 0) << sweep_retried;
  EXPECT_NE(sweep_retried.find("0 job(s) queued again"), std::string::npos) << sweep_retried;  // its one job is done
  EXPECT_EQ(run("retry 1 --sweep 1" + url).first, 2);
  const std::string sweeps_table = run("status" + url).second;
  EXPECT_NE(sweeps_table.find("cancelled"), std::string::npos) << sweeps_table;  // a column of its own
  auto [retry_status, retried] = run("retry " + std::to_string(job) + url);
  EXPECT_EQ(retry_status, 2);
  EXPECT_NE(retried.find("is not failed, lost or cancelled"), std::string::npos) << retried;
  EXPECT_EQ(run("diagram --x foo" + url).first, 2);
  EXPECT_EQ(run("status --url http://127.0.0.1:1").first, 1);
  EXPECT_EQ(run("submit --help").first, 0);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(root);
}

// GET /events streams each change of a job (server-sent events, numbered), from its sweep's
// submission to its result; GET /metrics counts the jobs, the queue and the requests.
TEST(Daemon, EventsStreamEveryChangeAndMetricsCountThem) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data);
  std::mutex m;
  std::vector<json> events;
  std::string pending;
  std::atomic<bool> done{false};
  std::thread listener([&] {
    auto c = d.client();
    c.Get("/api/v1/events?after=0", [&](const char* bytes, std::size_t n) {
      pending.append(bytes, n);
      for (auto end = pending.find("\n\n"); end != std::string::npos; end = pending.find("\n\n")) {
        const std::string block = pending.substr(0, end);
        pending.erase(0, end + 2);
        const auto at = block.find("data: ");
        if (at == std::string::npos) continue;
        const json e = json::parse(block.substr(at + 6));
        std::lock_guard lock(m);
        events.push_back(e);
        if (e["type"] == "job" && e["state"] == "done") done = true;
      }
      return !done.load();
    });
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto c = d.client();
  const json s = body(c.Post("/api/v1/sweeps", sweep("events", {2.0}).dump(), "application/json"));
  ASSERT_TRUE(waitFor([&] { return done.load(); }, 120)) << d.log();
  listener.join();
  std::lock_guard lock(m);
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events.front()["type"], "sweep");
  EXPECT_EQ(events.front()["sweep_id"], s["sweep_id"]);
  bool progress = false;
  for (std::size_t k = 1; k < events.size(); ++k) {
    EXPECT_GT(events[k]["seq"].get<std::uint64_t>(), events[k - 1]["seq"].get<std::uint64_t>());
    progress = progress || events[k].contains("progress");
  }
  EXPECT_TRUE(progress);
  EXPECT_EQ(events.back()["state"], "done");
  EXPECT_EQ(events.back()["job_id"], s["job_ids"][0]);
  const json health = body(c.Get("/api/v1/healthz"));
  for (const json& e : events) EXPECT_EQ(e["boot_id"], health["boot_id"]);

  // A number from an earlier run of the daemon (beyond this run's last) replays this run's.
  json replayed;
  std::string stream;
  c.Get("/api/v1/events?after=999999999", [&](const char* bytes, std::size_t n) {
    stream.append(bytes, n);
    const auto at = stream.find("data: "), end = stream.find("\n\n", at == std::string::npos ? 0 : at);
    if (at != std::string::npos && end != std::string::npos)
      replayed = json::parse(stream.substr(at + 6, end - at - 6));
    return replayed.is_null();
  });
  EXPECT_EQ(replayed["seq"], events.front()["seq"]) << replayed.dump();

  for (int k = 0; k < 3; ++k) c.Get("/api/v1/jobs/" + std::to_string(s["job_ids"][0].get<std::int64_t>()));
  // httplib records a request (its logger) just after sending the answer: the count may lag the
  // client by a moment.
  const std::string counted =
      "poreflow_http_requests_total{method=\"GET\",route=\"/api/v1/jobs/{id}\",status=\"200\"} 3";
  std::string text;
  ASSERT_TRUE(waitFor(
      [&] {
        const auto r = c.Get("/api/v1/metrics");
        text = r && r->status == 200 ? r->body : "";
        return text.find(counted) != std::string::npos;
      },
      5))
      << text;
  EXPECT_NE(text.find("poreflow_jobs{state=\"done\"} 1"), std::string::npos) << text;
  EXPECT_NE(text.find("poreflow_queue_depth 0"), std::string::npos) << text;
  EXPECT_NE(text.find("poreflow_http_request_duration_seconds_bucket{route=\"/api/v1/jobs/{id}\",le=\"+Inf\"} 3"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("poreflow_running_particle_steps_per_second"), std::string::npos);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// The page of web/ is served from the daemon itself, every file byte for byte, under a policy
// that lets it load nothing from elsewhere; the schemas the form is built from are the project's.
TEST(Daemon, ServesItsPageAndTheSchemasItIsBuiltFrom) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data);
  auto c = d.client();
  const auto index = c.Get("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_EQ(index->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(index->get_header_value("Content-Security-Policy").find("default-src 'self'"), std::string::npos);
  EXPECT_NE(index->body.find("<script type=\"module\" src=\"/app.js\">"), std::string::npos);
  int served = 0;
  for (const auto& entry : fs::directory_iterator(POREFLOW_WEB_DIR)) {
    const std::string name = entry.path().filename().string();
    const auto r = c.Get("/" + name);
    ASSERT_TRUE(r) << name;
    EXPECT_EQ(r->status, 200) << name;
    EXPECT_EQ(r->body, DaemonProcess::slurp(entry.path())) << name;
    const std::string ext = entry.path().extension().string();
    EXPECT_EQ(r->get_header_value("Content-Type")
                  .rfind(ext == ".js"    ? "text/javascript"
                         : ext == ".css" ? "text/css"
                                         : "text/html",
                         0),
              0u)
        << name;
    ++served;
  }
  EXPECT_GE(served, 10);
  EXPECT_EQ(c.Get("/nothing.js")->status, 404);
  EXPECT_EQ(c.Get("/app_js")->status, 404) << "the dot in a file name is literal";
  for (const char* which : {"job", "sweep", "result"})
    EXPECT_EQ(body(c.Get(std::string("/api/v1/schemas/") + which)),
              json::parse(DaemonProcess::slurp(fs::path(POREFLOW_SCHEMA_DIR) / (std::string(which) + ".schema.json"))));
  EXPECT_EQ(c.Get("/api/v1/schemas/other")->status, 404);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// A sweep's failed, lost and cancelled jobs are queued again in one request; the dry run times a
// sweep by the speed of the jobs this daemon finished, and before the first by a calibration of
// the engine on this machine, saying which.
TEST(Daemon, ASweepIsRetriedAndTheDryRunTimesItByTheJobsDone) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data);
  auto c = d.client();
  json dry = sweep("plan", {2.0, 2.2, 2.4});
  dry["dry_run"] = true;
  const json first = body(c.Post("/api/v1/sweeps", dry.dump(), "application/json"));
  EXPECT_EQ(first["speed_source"], "calibration") << first.dump();
  ASSERT_TRUE(first["job_particle_steps_per_s"].is_number());
  EXPECT_GT(first["job_particle_steps_per_s"].get<double>(), 1e4);  // any machine that runs a job
  EXPECT_NEAR(first["estimated_wall_s"].get<double>(),
              first["planned_particle_steps"].get<double>() / first["job_particle_steps_per_s"].get<double>(), 1e-6);
  EXPECT_NE(first["speed_basis"].get<std::string>().find("8000 spheres"), std::string::npos);
  const json submitted = body(c.Post("/api/v1/sweeps", sweep("retry", {2.0, 2.2}).dump(), "application/json"));
  const std::string sweep_path = "/api/v1/sweeps/" + std::to_string(submitted["sweep_id"].get<std::int64_t>());
  ASSERT_EQ(c.Post(sweep_path + "/cancel", "", "application/json")->status, 200);
  ASSERT_TRUE(waitFor([&] { return body(c.Get(sweep_path))["counts"]["cancelled"] == 2; }, 30)) << d.log();
  const auto bad = c.Post(sweep_path + "/retry", R"({"fresh": 1})", "application/json");
  EXPECT_EQ(bad->status, 400);
  EXPECT_EQ(body(bad)["field"], "fresh");
  EXPECT_EQ(c.Post("/api/v1/sweeps/999/retry", "", "application/json")->status, 404);
  EXPECT_EQ(body(c.Post(sweep_path + "/retry", "", "application/json"))["retried"], 2);
  ASSERT_TRUE(waitFor([&] { return body(c.Get(sweep_path))["counts"]["done"] == 2; }, 120)) << d.log();
  EXPECT_EQ(body(c.Post(sweep_path + "/retry", "", "application/json"))["retried"], 0) << "nothing left to retry";

  const json plan = body(c.Post("/api/v1/sweeps", dry.dump(), "application/json"));
  store::Database db((data / "poreflow.sqlite").string(), store::Database::Mode::ReadOnly);
  auto q = db.prepare("SELECT SUM(planned_particle_steps) FROM jobs WHERE state = 'done'");
  q.step();
  const double steps = q.getDouble(0);
  q.run();
  auto w = db.prepare(
      "SELECT SUM(ended_at - started_at) FROM attempts WHERE ended_at IS NOT NULL AND job_id IN "
      "(SELECT id FROM jobs WHERE state = 'done')");
  w.step();
  const double speed = steps / w.getDouble(0);
  w.run();
  ASSERT_TRUE(plan["job_particle_steps_per_s"].is_number());
  EXPECT_EQ(plan["speed_source"], "finished_jobs");
  EXPECT_NEAR(plan["job_particle_steps_per_s"].get<double>(), speed, 1e-9 * speed);
  // one worker: the three jobs one after another
  EXPECT_NEAR(plan["estimated_wall_s"].get<double>(), plan["planned_particle_steps"].get<double>() / speed, 1e-6);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}
