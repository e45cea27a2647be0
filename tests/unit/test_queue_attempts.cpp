// Every transition of a running job belongs to the attempt that claimed it (JobQueue.hpp): a
// stale attempt changes nothing, whichever transition it tries; expired leases are requeued
// while the daemon runs; a sweep's cancel and retry are one transaction; a worker survives a
// store that cannot record its job's failure; a busy job directory backs off. Real SQLite
// files, and the worker pool running real (tiny) jobs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <thread>

#include "engine/core/ThreadPool.hpp"
#include "engine/experiment/JobSpec.hpp"
#include "orchestrator/api/SweepRequest.hpp"
#include "orchestrator/jobdir/JobDirectory.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/store/Migrations.hpp"
#include "orchestrator/workers/WorkerPool.hpp"
#include "tests/unit/QueueTesting.hpp"

using namespace poreflow;
using store::Database;
using json = nlohmann::json;
using poreflow::testing::count;
using poreflow::testing::resultRow;
namespace fs = std::filesystem;

namespace {

struct TempData {
  fs::path dir = fs::temp_directory_path() / ("poreflow-attempts-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::string db_path;
  TempData() {
    fs::remove_all(dir);
    fs::create_directories(dir / "jobs");
    db_path = (dir / "poreflow.sqlite").string();
  }
  ~TempData() { fs::remove_all(dir); }
};

/// A real job of the engine, small enough to run in about a second.
queue::NewJob tinyJob(double D_over_dp) {
  const auto spec = engine::experiment::parseJobSpec({{"D_over_dp", D_over_dp},
                                                      {"Lz_mm", 3},
                                                      {"bed_height_mm", 1},
                                                      {"window", {{"t_max_s", 0.02}, {"arrest_s", 0.01}}}});
  return api::newJobOf(spec, 1e6);
}

queue::Submission sweepOf(std::vector<queue::NewJob> jobs) {
  queue::Submission s;
  s.name = "attempts";
  s.request = json::object();
  s.jobs = std::move(jobs);
  return s;
}

std::string text(Database& db, const std::string& sql) {
  auto q = db.prepare(sql);
  std::string out;
  while (q.step()) out += q.optText(0).value_or("NULL") + "\n";
  return out;
}

/// A data directory whose store a pool runs on: the queue on its own writer connection, and
/// the test's own connection `look` for reads and triggers (never the queue's, which a worker
/// may be inside a transaction on).
struct PoolStore {
  TempData t;
  Database writer{t.db_path, Database::Mode::ReadWrite};
  int version = store::migrate(writer);
  queue::JobQueue q{writer, "boot"};
  Database look{t.db_path, Database::Mode::ReadWrite};
};

/// Everything a transition could change, as one text: the job row, its attempts, the results.
std::string snapshot(Database& db) {
  return text(db,
              "SELECT json_array(state, attempt_id, lease_owner, lease_expires_at, progress, checkpoint_path, "
              "checkpoint_hash, sim_time_s, error, finished_at, not_before, deferrals, cancel_requested) FROM jobs") +
         text(db, "SELECT json_array(id, ended_at, outcome, sim_time_s, error) FROM attempts ORDER BY id") +
         text(db, "SELECT json_array(job_id, state) FROM results");
}

/// A transition tried by an attempt; true when the queue accepted it.
using Transition = std::function<bool(queue::JobQueue&, const queue::Lease&)>;

const std::vector<std::pair<std::string, Transition>>& transitions() {
  static const std::vector<std::pair<std::string, Transition>> all = {
      {"complete", [](queue::JobQueue& q, const queue::Lease& l) { return q.complete(l, resultRow()); }},
      {"fail", [](queue::JobQueue& q, const queue::Lease& l) { return q.fail(l, "stale failure"); }},
      {"stopped", [](queue::JobQueue& q, const queue::Lease& l) { return q.stopped(l, 0.3); }},
      {"defer", [](queue::JobQueue& q, const queue::Lease& l) { return q.defer(l, "busy", 5, 300).has_value(); }},
      {"recordCheckpoint",
       [](queue::JobQueue& q, const queue::Lease& l) { return q.recordCheckpoint(l, "stale.pfjob", 0.9, "ffff"); }},
      {"heartbeat",
       [](queue::JobQueue& q, const queue::Lease& l) {
         return q.heartbeat(l, {{"stale", true}}, 60.0) != queue::LeaseStatus::Lost;
       }},
  };
  return all;
}

template <class Predicate>
bool waitFor(Predicate done, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

workers::PoolConfig quickPool(const fs::path& data, int workers) {
  workers::PoolConfig c;
  c.data_dir = data;
  c.workers = std::min(workers, engine::usableCpus());
  c.heartbeat_every_s = 0.05;
  c.checkpoint_every_s = 0.2;
  c.idle_poll_s = 0.02;
  c.reap_every_s = 0.05;
  c.worker_nice = 0;
  return c;
}

}  // namespace

// For each transition, an attempt whose lease expired changes nothing: while its job waits as
// lost, and after a second attempt claimed it. The second attempt's own transition then works.
TEST(JobQueueAttempts, AStaleAttemptChangesNothing) {
  for (const bool reclaimed : {false, true})
    for (const auto& [name, transition] : transitions()) {
      SCOPED_TRACE(name + (reclaimed ? " after a second claim" : " while lost"));
      TempData t;
      Database db(t.db_path, Database::Mode::ReadWrite);
      store::migrate(db);
      double now = 100.0;
      queue::JobQueue q(db, "boot", [&] { return now; });
      q.submit(sweepOf({tinyJob(2.0)}));
      const auto first = q.claim("w0", 10.0);
      ASSERT_TRUE(first);
      ASSERT_TRUE(q.recordCheckpoint(*first, "jobs/1/checkpoint.pfjob", 0.1, "aaaa"));
      now = 120.0;
      ASSERT_EQ(q.requeueLost(), 1);
      std::optional<queue::Lease> second;
      if (reclaimed) {
        second = q.claim("w1", 10.0);
        ASSERT_TRUE(second);
        ASSERT_NE(second->attempt_id, first->attempt_id);
      }
      const std::string before = snapshot(db);
      EXPECT_FALSE(transition(q, *first));
      EXPECT_EQ(snapshot(db), before);
      if (reclaimed) {
        EXPECT_TRUE(transition(q, *second));
        EXPECT_NE(snapshot(db), before);
      }
    }
}

// A lease that expires while the daemon runs (its worker stalled: here a second queue on its
// own connection that claims a job and never beats) is requeued by the pool's reaper, run to
// its end by a worker, and the stalled attempt's late result is refused.
TEST(JobQueueAttempts, ExpiredLeasesAreRequeuedWhileTheDaemonRuns) {
  PoolStore fixture;
  auto& [t, writer, version, q, look] = fixture;
  const auto submitted = q.submit(sweepOf({tinyJob(2.0), tinyJob(2.1)}));
  Database stalled_db(t.db_path, Database::Mode::ReadWrite);
  queue::JobQueue stalled(stalled_db, "boot");
  const auto stale = stalled.claim("stalled", 0.3);
  ASSERT_TRUE(stale);
  {
    workers::WorkerPool pool(quickPool(t.dir, 2), q);
    ASSERT_TRUE(waitFor([&] { return count(look, "SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 2; }, 120))
        << text(look, "SELECT state || ' ' || COALESCE(error, '') FROM jobs");
  }
  EXPECT_FALSE(stalled.complete(*stale, resultRow()));
  EXPECT_FALSE(stalled.fail(*stale, "late"));
  EXPECT_EQ(count(look, "SELECT COUNT(*) FROM results"), 2);
  auto outcomes = look.prepare(
      "SELECT group_concat(outcome, ',') FROM (SELECT outcome FROM attempts WHERE job_id = ? "
      "ORDER BY id)");
  outcomes.bind(1, stale->job_id);
  outcomes.step();
  EXPECT_EQ(outcomes.getText(0), "lost,done");
  EXPECT_EQ(submitted.job_ids.size(), 2u);
}

// cancelSweep and retrySweep are one transaction each: a failure at the sweep's third job
// (a trigger on the queue's own connection) leaves the first two unchanged as well.
TEST(JobQueueAttempts, CancelAndRetryOfASweepAreOneTransaction) {
  TempData t;
  Database db(t.db_path, Database::Mode::ReadWrite);
  store::migrate(db);
  queue::JobQueue q(db, "boot");
  const auto s = q.submit(sweepOf({tinyJob(2.0), tinyJob(2.1), tinyJob(2.2), tinyJob(2.3)}));
  const auto third = std::to_string(s.job_ids[2]);
  db.exec("CREATE TEMP TRIGGER refuse BEFORE UPDATE OF state ON main.jobs WHEN NEW.id = " + third +
          " BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  EXPECT_THROW(q.cancelSweep(s.sweep_id), store::StoreError);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'"), 4);
  db.exec("DROP TRIGGER refuse");
  EXPECT_EQ(q.cancelSweep(s.sweep_id), 4);
  db.exec("CREATE TEMP TRIGGER refuse BEFORE UPDATE OF state ON main.jobs WHEN NEW.id = " + third +
          " BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  EXPECT_THROW(q.retrySweep(s.sweep_id, false), store::StoreError);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'cancelled'"), 4);
  db.exec("DROP TRIGGER refuse");
  EXPECT_EQ(q.retrySweep(s.sweep_id, false), 4);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'"), 4);
}

// A job whose spec the engine refuses fails; when the store cannot record that failure (a
// trigger refuses it), the worker thread survives, the lease expires, and once the store
// records again the job fails with its reason. Before, the throw escaped the thread and ended
// the process.
TEST(JobQueueAttempts, AWorkerSurvivesAStoreThatCannotRecordTheFailure) {
  PoolStore fixture;
  auto& [t, writer, version, q, look] = fixture;
  queue::NewJob bad = tinyJob(2.0);
  bad.spec["mu_s"] = "not a number";
  bad.spec_hash = "bad";
  q.submit(sweepOf({bad}));
  look.exec(
      "CREATE TRIGGER refuse BEFORE UPDATE OF state ON jobs WHEN NEW.state = 'failed' "
      "BEGIN SELECT RAISE(ABORT, 'disk I/O error (injected)'); END");
  workers::PoolConfig c = quickPool(t.dir, 1);
  c.lease_s = 0.3;
  workers::WorkerPool pool(c, q);
  ASSERT_TRUE(waitFor([&] { return count(look, "SELECT COUNT(*) FROM attempts") >= 2; }, 30));
  EXPECT_EQ(count(look, "SELECT COUNT(*) FROM jobs WHERE state = 'failed'"), 0);
  look.exec("DROP TRIGGER refuse");
  ASSERT_TRUE(waitFor([&] { return count(look, "SELECT COUNT(*) FROM jobs WHERE state = 'failed'") == 1; }, 30));
  EXPECT_NE(text(look, "SELECT error FROM jobs").find("mu_s"), std::string::npos)
      << text(look, "SELECT error FROM jobs");
}

// A job whose directory is held by an older run is deferred with a doubling wait instead of
// being claimed again at once in a loop; once the directory is free it runs to its end.
TEST(JobQueueAttempts, ABusyJobDirectoryBacksOff) {
  PoolStore fixture;
  auto& [t, writer, version, q, look] = fixture;
  const auto s = q.submit(sweepOf({tinyJob(2.0)}));
  auto holder = std::make_unique<jobdir::JobDirectory>(t.dir / "jobs" / std::to_string(s.job_ids[0]));
  workers::PoolConfig c = quickPool(t.dir, 1);
  c.busy_backoff_s = 0.4;
  workers::WorkerPool pool(c, q);
  ASSERT_TRUE(waitFor([&] { return count(look, "SELECT deferrals FROM jobs") >= 1; }, 30));
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  // Claims at 0, 0.4 and 1.2 s at most in this second; without the wait, one every poll (20 ms).
  EXPECT_LE(count(look, "SELECT COUNT(*) FROM attempts"), 3);
  EXPECT_EQ(count(look, "SELECT COUNT(*) FROM attempts WHERE error LIKE 'job directory busy%'"),
            count(look, "SELECT COUNT(*) FROM attempts WHERE ended_at IS NOT NULL"));
  holder.reset();
  ASSERT_TRUE(waitFor([&] { return count(look, "SELECT COUNT(*) FROM jobs WHERE state = 'done'") == 1; }, 120))
      << text(look, "SELECT state || ' ' || COALESCE(error, '') FROM jobs");
  EXPECT_EQ(count(look, "SELECT deferrals FROM jobs"), 0);
}
