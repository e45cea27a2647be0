// Which jobs the phase diagram and the Froude plot pool (orchestrator/diagram/PhaseDiagram.hpp),
// on a real SQLite file: the study's answers hold the paper's law and protocol only, and a sweep
// of model switches, of draining beds or of single orifices at the same points is seen through
// its own sweep id. Every job here is continuous
// with an Fr_m, so a missing filter shows in both answers.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "orchestrator/api/SweepRequest.hpp"
#include "orchestrator/diagram/PhaseDiagram.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/store/Migrations.hpp"

using namespace poreflow;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

queue::NewJob point(double D_over_dp, const json& extra) {
  json spec = {{"D_over_dp", D_over_dp}};
  spec.update(extra);
  return api::newJobOf(engine::experiment::parseJobSpec(spec), 1e6);
}

/// A continuous result with no clogs, its document written where the diagram reads it.
queue::ResultRow continuous(const fs::path& data, std::int64_t job_id, double Fr_m) {
  queue::ResultRow r;
  r.state = "continuous";
  r.Fr_m = Fr_m;
  r.n_exits = 1000;
  r.t_end_s = 0.2;
  r.result_path = r.series_path = "result-" + std::to_string(job_id) + ".json";
  r.result_hash = r.series_hash = "0";
  std::ofstream(data / r.result_path) << json{{"clogs",
                                               {{"clog_durations_s", json::array()},
                                                {"censored_clog_s", nullptr},
                                                {"arrested", false},
                                                {"avalanche_sizes", json::array({1000})}}}};
  return r;
}

struct Study {
  fs::path data = fs::temp_directory_path() / ("poreflow-diagram-" + std::to_string(::getpid()));
  std::unique_ptr<store::Database> db;
  std::unique_ptr<queue::JobQueue> q;
  Study() {
    fs::remove_all(data);
    fs::create_directories(data);
    db = std::make_unique<store::Database>((data / "poreflow.sqlite").string(), store::Database::Mode::ReadWrite);
    store::migrate(*db);
    q = std::make_unique<queue::JobQueue>(*db, "boot");
  }
  ~Study() { fs::remove_all(data); }

  /// A sweep of `points` (with the spec fields `extra`), each run to a continuous result with
  /// Fr_m = 0.01 D/dp + Fr_offset.
  std::int64_t finishedSweep(const std::vector<double>& points, const json& extra, double Fr_offset) {
    queue::Submission s;
    s.name = extra.empty() ? "paper" : extra.dump();
    s.request = json::object();
    for (double D : points) s.jobs.push_back(point(D, extra));
    const std::int64_t id = q->submit(s).sweep_id;
    while (const auto lease = q->claim("w0", 10.0)) {
      const double Fr_m = 0.01 * lease->spec["D_over_dp"].get<double>() + Fr_offset;
      EXPECT_TRUE(q->complete(*lease, continuous(data, lease->job_id, Fr_m)));
    }
    return id;
  }
};

diagram::FroudeQuery ofSweep(std::int64_t sweep_id) {
  diagram::FroudeQuery q;
  q.sweep_id = sweep_id;
  return q;
}

std::vector<double> FrOf(const json& froude) {
  std::vector<double> Fr;
  for (const json& p : froude["points"]) Fr.push_back(p["Fr_m"]);
  return Fr;
}

}  // namespace

TEST(PhaseDiagram, TheStudysAnswersPoolThePapersLawAndOtherSweepsAreSeenByName) {
  Study st;
  const std::int64_t paper = st.finishedSweep({5.0, 6.0}, json::object(), 0.0);
  const std::int64_t switched = st.finishedSweep({5.0}, {{"model", {{"rolling_guard", false}}}}, 0.5);
  const std::int64_t drained = st.finishedSweep({6.0}, {{"reinsert", false}}, 0.7);
  const std::int64_t orifice = st.finishedSweep({5.0}, {{"geometry", "orifice"}, {"Do_over_dp", 6.0}}, 0.9);
  diagram::PhaseDiagram d(st.data);

  EXPECT_EQ(FrOf(d.froude(*st.db, {})), (std::vector<double>{0.05, 0.06}));
  EXPECT_EQ(FrOf(d.froude(*st.db, ofSweep(paper))), (std::vector<double>{0.05, 0.06}));
  EXPECT_EQ(FrOf(d.froude(*st.db, ofSweep(switched))), (std::vector<double>{0.55}));
  EXPECT_EQ(FrOf(d.froude(*st.db, ofSweep(drained))), (std::vector<double>{0.01 * 6.0 + 0.7}));
  EXPECT_EQ(FrOf(d.froude(*st.db, ofSweep(orifice))), (std::vector<double>{0.01 * 5.0 + 0.9}));

  // D/dp 5 is one cell of one job under the paper's law, whatever the switched and orifice sweeps
  // hold there.
  const auto cells = [&](std::optional<std::int64_t> sweep, std::uint64_t version) {
    diagram::DiagramQuery q{"D_over_dp", "mu_s", {{"e", 0.6}, {"Lx_mm", 6.0}}, sweep, std::nullopt};
    return json::parse(d.diagram(*st.db, q, version))["cells"];
  };
  const json study = cells(std::nullopt, 1);
  ASSERT_EQ(study.size(), 2u) << study.dump();
  EXPECT_EQ(study[0]["replicas"], 1);
  EXPECT_EQ(study[0]["Fr_m"], 0.05);
  EXPECT_EQ(study[1]["replicas"], 1);  // the drained sweep's D/dp 6 is not a replica
  EXPECT_EQ(study[1]["Fr_m"], 0.06);
  const json own = cells(switched, 1);
  ASSERT_EQ(own.size(), 1u) << own.dump();
  EXPECT_EQ(own[0]["Fr_m"], 0.55);
  EXPECT_EQ(cells(paper, 1), study);
}

namespace {
std::string setupOf(const json& spec) { return engine::experiment::parseJobSpec(spec).study_setup_hash; }

json diagramOf(diagram::PhaseDiagram& d, store::Database& db, std::optional<std::int64_t> sweep,
               std::optional<std::string> setup, std::uint64_t version) {
  diagram::DiagramQuery q{"D_over_dp", "mu_s", {{"e", 0.6}, {"Lx_mm", 6.0}}, sweep, std::move(setup)};
  return json::parse(d.diagram(db, q, version));
}
}  // namespace

// Issue 23: jobs that differ in anything but the axes and seeds (frame height, mu_r, window)
// are other setups, never replicas; the study pools the paper's protocol and lists the others.
TEST(PhaseDiagram, PoolsOneSetupTheOthersListedWithHowTheyDiffer) {
  Study st;
  st.finishedSweep({5.0, 6.0}, json::object(), 0.0);
  st.finishedSweep({5.0}, {{"seeds", {{"packing", 2}}}}, 0.001);  // a replica of the paper's D/dp 5
  const std::int64_t low = st.finishedSweep({5.0, 6.0}, {{"Lz_mm", 5}}, 0.3);
  st.finishedSweep({5.0}, {{"window", {{"t_max_s", 4}}}}, 0.5);
  st.finishedSweep({5.0}, {{"mu_r", 0.1}}, 0.7);
  diagram::PhaseDiagram d(st.data);
  const std::string paper = setupOf({{"D_over_dp", 5}}), lz5 = setupOf({{"D_over_dp", 5}, {"Lz_mm", 5}});

  const json study = diagramOf(d, *st.db, std::nullopt, std::nullopt, 1);
  EXPECT_EQ(study["setup"]["hash"], paper);
  EXPECT_EQ(study["setup"]["paper"], true);
  ASSERT_EQ(study["cells"].size(), 2u) << study.dump();
  EXPECT_EQ(study["cells"][0]["replicas"], 2);
  EXPECT_NEAR(study["cells"][0]["Fr_m"].get<double>(), 0.0505, 1e-12);  // the two replicas' mean
  EXPECT_EQ(study["cells"][1]["replicas"], 1);
  for (const json& c : study["cells"]) EXPECT_EQ(c["setup"], paper);
  // Four setups at e 0.6, Lx 6: the paper's first, then by their number of jobs.
  ASSERT_EQ(study["setups"].size(), 4u) << study["setups"].dump();
  EXPECT_EQ(study["setups"][0]["jobs"], 3);
  EXPECT_EQ(study["setups"][1]["hash"], lz5);
  EXPECT_EQ(study["setups"][1]["differences"], json::parse(R"([{"field": "Lz_mm", "value": 5.0, "paper": 20.0}])"));
  EXPECT_EQ(study["setups"][2]["jobs"], 1);

  const json other = diagramOf(d, *st.db, std::nullopt, lz5, 1);
  ASSERT_EQ(other["cells"].size(), 2u);
  EXPECT_EQ(other["cells"][0]["Fr_m"], 0.35);
  EXPECT_EQ(other["setup"]["paper"], false);
  EXPECT_EQ(diagramOf(d, *st.db, low, std::nullopt, 1)["setup"]["hash"], lz5);  // a sweep's own setup

  // A setup with no job here: no cell, and the list to choose from.
  const json none = diagramOf(d, *st.db, std::nullopt, std::string("0123456789abcdef"), 1);
  EXPECT_TRUE(none["cells"].empty());
  EXPECT_EQ(none["setup"]["jobs"], 0);
  EXPECT_EQ(none["setups"].size(), 4u);

  // The Froude fit pools the same way.
  EXPECT_EQ(FrOf(d.froude(*st.db, {})), (std::vector<double>{0.05, 0.01 * 5.0 + 0.001, 0.06}));
  diagram::FroudeQuery windowed;
  windowed.setup = setupOf({{"D_over_dp", 5}, {"window", {{"t_max_s", 4}}}});
  EXPECT_EQ(FrOf(d.froude(*st.db, windowed)), (std::vector<double>{0.55}));
  EXPECT_EQ(d.froude(*st.db, windowed)["setup"]["differences"][0]["field"], "window.t_max_s");
}

// Without the paper's protocol among them, the setup with the most jobs is pooled.
TEST(PhaseDiagram, WithoutThePapersSetupTheOneWithMostJobsIsPooled) {
  Study st;
  st.finishedSweep({5.0}, {{"Lz_mm", 5}}, 0.3);
  st.finishedSweep({5.0, 6.0}, {{"mu_r", 0.1}}, 0.7);
  diagram::PhaseDiagram d(st.data);
  const json study = diagramOf(d, *st.db, std::nullopt, std::nullopt, 1);
  EXPECT_EQ(study["setup"]["hash"], setupOf({{"D_over_dp", 5}, {"mu_r", 0.1}}));
  ASSERT_EQ(study["cells"].size(), 2u);
  EXPECT_EQ(study["cells"][0]["Fr_m"], 0.75);
}

// A store from before migration 0005 names no setups: its jobs are in no diagram until the
// daemon gives them theirs from their specs.
TEST(PhaseDiagram, JobsStoredBeforeSetupsAreGivenThem) {
  Study st;
  st.finishedSweep({5.0, 6.0}, json::object(), 0.0);
  st.db->exec("UPDATE jobs SET study_setup_hash = NULL");
  st.db->exec("DELETE FROM study_setups");
  diagram::PhaseDiagram d(st.data);
  EXPECT_TRUE(diagramOf(d, *st.db, std::nullopt, std::nullopt, 1)["cells"].empty());
  const int given = st.q->backfillStudySetups([](const json& spec) -> std::optional<std::pair<std::string, json>> {
    const auto s = engine::experiment::parseJobSpec(spec);
    return std::pair{s.study_setup_hash, s.study_setup};
  });
  EXPECT_EQ(given, 2);
  const json study = diagramOf(d, *st.db, std::nullopt, std::nullopt, 2);
  EXPECT_EQ(study["cells"].size(), 2u);
  EXPECT_EQ(study["setup"]["paper"], true);
  EXPECT_EQ(st.q->backfillStudySetups([](const json&) { return std::nullopt; }), 0);  // none left
}
