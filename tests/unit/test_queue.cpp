// The job queue (orchestrator/queue/JobQueue.hpp) on a real SQLite file: the migrations, and
// the queue's invariants, named as such.
#include <gtest/gtest.h>

#include <unistd.h>
#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "orchestrator/api/SweepRequest.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/store/Migrations.hpp"
#include "tests/unit/QueueTesting.hpp"

using namespace poreflow;
using store::Database;
using json = nlohmann::json;
using poreflow::testing::count;
using poreflow::testing::resultRow;
namespace fs = std::filesystem;

namespace {

struct TempDb {
  fs::path dir = fs::temp_directory_path() / ("poreflow-queue-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::string path;
  TempDb() {
    fs::remove_all(dir);
    fs::create_directories(dir);
    path = (dir / "poreflow.sqlite").string();
  }
  ~TempDb() { fs::remove_all(dir); }
};

queue::NewJob point(double D_over_dp, std::int64_t seed = 1) {
  return api::newJobOf(engine::experiment::parseJobSpec({{"D_over_dp", D_over_dp}, {"seeds", {{"packing", seed}}}}),
                       1e6);
}

queue::Submission sweepOf(int points, int priority = 0) {
  queue::Submission s;
  s.name = "test";
  s.request = json::object();
  s.priority = priority;
  for (int k = 0; k < points; ++k) s.jobs.push_back(point(2.0 + 0.01 * k));
  return s;
}

std::string stateOf(Database& db, std::int64_t id) {
  auto q = db.prepare("SELECT state FROM jobs WHERE id = ?");
  q.bind(1, id);
  q.step();
  return q.getText(0);
}

}  // namespace

TEST(Store, MigrationsAreAppliedOnceAndANewerDatabaseIsRefused) {
  TempDb t;
  {
    Database db(t.path, Database::Mode::ReadWrite);
    EXPECT_EQ(store::migrate(db), store::knownMigrations().back().version);
    EXPECT_EQ(store::migrate(db), store::knownMigrations().back().version);  // again: nothing to do
    EXPECT_EQ(count(db, "SELECT COUNT(*) FROM schema_migrations"),
              static_cast<std::int64_t>(store::knownMigrations().size()));
    auto mode = db.prepare("PRAGMA journal_mode");
    mode.step();
    EXPECT_EQ(mode.getText(0), "wal");
    db.exec("INSERT INTO schema_migrations (version, name, applied_at) VALUES (999, '0999_future.sql', 0)");
  }
  const auto before = fs::file_size(t.path);
  Database db(t.path, Database::Mode::ReadWrite);
  try {
    store::migrate(db);
    ADD_FAILURE() << "a database of a newer schema was accepted";
  } catch (const store::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 999, newer than this poreflowd knows"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(fs::file_size(t.path), before);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM schema_migrations WHERE version = 999"), 1);
  // A reader cannot write.
  Database reader(t.path, Database::Mode::ReadOnly);
  EXPECT_THROW(reader.exec("DELETE FROM jobs"), store::StoreError);
}

// A store of version 6, from before the growth fill was the default: its specs, setups and sweeps
// that name no fill were filled by rounds. Migration 7 names the rounds in each (the hashes,
// which leave "fill": "rounds" out, stay as stored), so a stored point never reads back as growth;
// a growth point is left as it was.
TEST(Store, TheStoresOldPointsNameTheirRoundsFillAndKeepTheirHashes) {
  TempDb t;
  Database db(t.path, Database::Mode::ReadWrite);
  ASSERT_EQ(store::migrate(db, 6), 6);
  namespace ex = engine::experiment;
  const ex::JobSpec rounds = ex::parseJobSpec({{"D_over_dp", 3.5}, {"fill", "rounds"}});
  const ex::JobSpec growth = ex::parseJobSpec({{"D_over_dp", 4.0}});
  queue::Submission s;
  s.name = "before the growth";
  s.request = {{"grid", {{"D_over_dp", {3.5}}}}};
  s.jobs = {api::newJobOf(rounds, 1e6), api::newJobOf(growth, 1e6)};
  {
    queue::JobQueue q(db, "boot");
    q.submit(s);
  }
  // As version 6 stored them: a rounds spec and setup named no fill.
  db.exec("UPDATE jobs SET spec = json_remove(spec, '$.fill') WHERE json_extract(spec, '$.fill') = 'rounds'");
  db.exec(
      "UPDATE study_setups SET setup = json_remove(setup, '$.fill') WHERE json_extract(setup, '$.fill') = 'rounds'");
  // A row that is not JSON (a hand edit) is left as it is, and does not stop the migration.
  db.exec("INSERT INTO sweeps (name, request, priority, created_at) VALUES ('hand-made', 'not json', 0, 0)");
  EXPECT_EQ(store::migrate(db), store::knownMigrations().back().version);
  auto jobs = db.prepare("SELECT spec_hash, spec, study_setup_hash FROM jobs ORDER BY id");
  std::vector<ex::JobSpec> read;
  while (jobs.step()) {
    read.push_back(ex::parseJobSpec(json::parse(jobs.getText(1))));
    EXPECT_EQ(read.back().hash, jobs.getText(0));
    EXPECT_EQ(read.back().study_setup_hash, jobs.getText(2));
  }
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].fill, ex::FillMethod::Rounds);
  EXPECT_EQ(read[0].hash, rounds.hash);
  EXPECT_EQ(read[1].fill, ex::FillMethod::Growth);
  EXPECT_EQ(read[1].canonical, growth.canonical);
  auto setups = db.prepare("SELECT hash, setup FROM study_setups ORDER BY hash");
  int named = 0;
  while (setups.step()) {
    const json setup = json::parse(setups.getText(1));
    const ex::JobSpec& of = setups.getText(0) == rounds.study_setup_hash ? rounds : growth;
    EXPECT_EQ(setup, of.study_setup) << setups.getText(0);
    ++named;
  }
  EXPECT_EQ(named, 2);
  auto sweep = db.prepare("SELECT request FROM sweeps ORDER BY id");
  ASSERT_TRUE(sweep.step());
  EXPECT_EQ(json::parse(sweep.getText(0))["base"]["fill"], "rounds");
  EXPECT_EQ(json::parse(sweep.getText(0))["grid"]["D_over_dp"][0], 3.5);
  ASSERT_TRUE(sweep.step());
  EXPECT_EQ(sweep.getText(0), "not json");
}

// Eight workers, each with its own connection (as separate processes would have), claim from
// one queue of 200 jobs until it is empty: every job is leased exactly once.
TEST(JobQueue, NoJobIsLeasedTwice) {
  TempDb t;
  {
    Database db(t.path, Database::Mode::ReadWrite);
    store::migrate(db);
    queue::JobQueue q(db, "boot");
    q.submit(sweepOf(200));
  }
  std::mutex m;
  std::map<std::int64_t, int> leased;
  std::vector<std::thread> workers;
  for (int w = 0; w < 8; ++w)
    workers.emplace_back([&, w] {
      Database db(t.path, Database::Mode::ReadWrite);
      queue::JobQueue q(db, "boot");
      const std::string name = "w" + std::to_string(w);
      while (const auto lease = q.claim(name, 60.0)) {
        std::lock_guard lock(m);
        ++leased[lease->job_id];
      }
    });
  for (auto& w : workers) w.join();
  EXPECT_EQ(leased.size(), 200u);
  for (const auto& [id, n] : leased) EXPECT_EQ(n, 1) << "job " << id;
  Database db(t.path, Database::Mode::ReadWrite);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM attempts"), 200);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'running'"), 200);
}

// A lease whose heartbeat stopped past its expiry is lost and claimable again; the first
// worker's heartbeat then learns it lost the job. Jobs of another daemon run are lost at once.
TEST(JobQueue, ExpiredLeaseIsRequeued) {
  TempDb t;
  Database db(t.path, Database::Mode::ReadWrite);
  store::migrate(db);
  double now = 1000.0;
  queue::JobQueue q(db, "boot", [&] { return now; });
  q.submit(sweepOf(2));
  const auto first = q.claim("w0", 60.0);
  ASSERT_TRUE(first);
  EXPECT_EQ(q.heartbeat(*first, json::object(), 60.0), queue::LeaseStatus::Held);
  now += 59.0;
  EXPECT_EQ(q.requeueLost(), 0);  // within its lease
  now += 2.0;
  EXPECT_EQ(q.requeueLost(), 1);
  EXPECT_EQ(stateOf(db, first->job_id), "lost");
  const auto second = q.claim("w1", 60.0);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->job_id, first->job_id);  // lost jobs are claimed like queued ones, in order
  EXPECT_EQ(q.heartbeat(*first, json::object(), 60.0), queue::LeaseStatus::Lost);
  EXPECT_EQ(q.heartbeat(*second, json::object(), 60.0), queue::LeaseStatus::Held);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM attempts WHERE outcome = 'lost'"), 1);
  // A new daemon run: what the old one left running is lost at once.
  queue::JobQueue next(db, "boot2", [&] { return now; });
  EXPECT_EQ(next.requeueLost(), 1);
  EXPECT_EQ(stateOf(db, second->job_id), "lost");
}

// The result of a job requeued after its lease expired, and finished by a second attempt, is
// stored once: the late first attempt's result is ignored.
TEST(JobQueue, AResultIsStoredExactlyOnce) {
  TempDb t;
  Database db(t.path, Database::Mode::ReadWrite);
  store::migrate(db);
  double now = 0.0;
  queue::JobQueue q(db, "boot", [&] { return now; });
  q.submit(sweepOf(1));
  const auto first = q.claim("w0", 10.0);
  now = 20.0;
  q.requeueLost();
  const auto second = q.claim("w1", 10.0);
  ASSERT_TRUE(first && second);
  EXPECT_TRUE(q.complete(*second, resultRow()));
  EXPECT_FALSE(q.complete(*first, resultRow()));
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM results"), 1);
  EXPECT_EQ(stateOf(db, first->job_id), "done");
  // A late result of a job that is only requeued (not claimed again yet) is refused too: the
  // attempt was declared lost, and the job runs again from its checkpoint.
  q.submit(sweepOf(2));
  const auto third = q.claim("w0", 10.0);
  now = 40.0;
  q.requeueLost();
  EXPECT_FALSE(q.complete(*third, resultRow()));
  EXPECT_EQ(stateOf(db, third->job_id), "lost");
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM results"), 1);
}

// A point submitted again attaches to its job (queued, running) or reuses its result (done);
// a cancelled one is queued again. Priorities order the claims.
TEST(JobQueue, EqualPointsAreOneJobAndPrioritiesOrderClaims) {
  TempDb t;
  Database db(t.path, Database::Mode::ReadWrite);
  store::migrate(db);
  queue::JobQueue q(db, "boot");
  const auto a = q.submit(sweepOf(3));
  EXPECT_EQ(a.created, 3);
  const auto lease = q.claim("w0", 60.0);
  q.complete(*lease, resultRow());
  EXPECT_TRUE(q.cancel(a.job_ids[2]));
  const auto b = q.submit(sweepOf(4, 5));
  EXPECT_EQ(b.job_ids[0], a.job_ids[0]);
  EXPECT_EQ(b.reused, 1);
  EXPECT_EQ(b.attached, 2);
  EXPECT_EQ(b.created, 1);
  EXPECT_EQ(stateOf(db, a.job_ids[2]), "queued");
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM jobs"), 4);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM sweep_jobs"), 7);
  // Priority 5 for the points of the second sweep; a third sweep of priority 9 goes first.
  queue::Submission urgent = sweepOf(0, 9);
  urgent.jobs.push_back(point(7.0));
  const auto c = q.submit(urgent);
  EXPECT_EQ(q.claim("w0", 60.0)->job_id, c.job_ids[0]);
  EXPECT_EQ(q.claim("w0", 60.0)->job_id, a.job_ids[1]);
}

// Cancel and retry follow the state machine; a running job's cancel is a request its worker
// sees at the next heartbeat, after which it stops into cancelled.
TEST(JobQueue, CancelAndRetryFollowTheStateMachine) {
  TempDb t;
  Database db(t.path, Database::Mode::ReadWrite);
  store::migrate(db);
  queue::JobQueue q(db, "boot");
  const auto s = q.submit(sweepOf(3));
  const auto run = q.claim("w0", 60.0);
  EXPECT_TRUE(q.cancel(run->job_id));
  EXPECT_EQ(stateOf(db, run->job_id), "running");
  EXPECT_EQ(q.heartbeat(*run, json::object(), 60.0), queue::LeaseStatus::CancelRequested);
  q.recordCheckpoint(*run, "jobs/1/checkpoint.pfjob", 0.5, "0123456789abcdef");
  q.stopped(*run, 0.5);
  EXPECT_EQ(stateOf(db, run->job_id), "cancelled");
  EXPECT_FALSE(q.cancel(run->job_id));  // already finished
  EXPECT_TRUE(q.retry(run->job_id, false));
  EXPECT_FALSE(q.retry(run->job_id, false));  // queued: nothing to retry
  const auto again = q.claim("w0", 60.0);
  EXPECT_EQ(again->job_id, run->job_id);
  EXPECT_TRUE(again->resume);  // from its checkpoint
  q.fail(*again, "blew up at t = 0.1 s");
  EXPECT_EQ(stateOf(db, run->job_id), "failed");
  EXPECT_TRUE(q.retry(run->job_id, true));
  const auto fresh = q.claim("w0", 60.0);
  EXPECT_EQ(fresh->job_id, run->job_id);
  EXPECT_FALSE(fresh->resume);  // fresh asked for: the checkpoint is forgotten
  // A shutdown stop (no cancel asked) returns the job to the queue.
  q.stopped(*fresh, 0.2);
  EXPECT_EQ(stateOf(db, run->job_id), "queued");
  EXPECT_EQ(q.cancelSweep(s.sweep_id), 3);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'cancelled'"), 3);
}
