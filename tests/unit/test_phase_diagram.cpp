// Which jobs the phase diagram and the Froude plot pool (orchestrator/diagram/PhaseDiagram.hpp),
// on a real SQLite file: the study's answers hold the paper's law and protocol only, and a sweep
// of model switches, of draining beds or of single orifices at the same points is seen through
// its own sweep id. Every job here is continuous
// with an Fr_m, so a missing filter shows in both answers.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "orchestrator/diagram/PhaseDiagram.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/store/Migrations.hpp"

using namespace poreflow;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

queue::NewJob point(double D_over_dp, const json& extra) {
  queue::NewJob j;
  j.spec = {{"D_over_dp", D_over_dp}};
  j.spec.update(extra);
  j.spec_hash = j.spec.dump();
  j.D_over_dp = D_over_dp;
  j.mu_s = 0.3;
  j.e = 0.6;
  j.Lx_mm = 6;
  j.planned_particle_steps = 1e6;
  return j;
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
  std::ofstream(data / r.result_path) << json{
      {"clogs", {{"clog_durations_s", json::array()}, {"censored_clog_s", nullptr}, {"arrested", false},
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
    diagram::DiagramQuery q{"D_over_dp", "mu_s", {{"e", 0.6}, {"Lx_mm", 6.0}}, sweep};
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
