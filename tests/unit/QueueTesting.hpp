#pragma once
// Helpers of the queue's tests (test_queue.cpp, test_queue_attempts.cpp): a result row to
// complete a job with, and one number read from the store.
#include <cstdint>
#include <string>

#include "orchestrator/queue/JobQueue.hpp"

namespace poreflow::testing {

inline queue::ResultRow resultRow() {
  queue::ResultRow r;
  r.state = "clogged";
  r.n_clogs = 3;
  r.n_exits = 40;
  r.t_end_s = 0.1;
  r.result_path = r.series_path = std::string("jobs/x/result.json");
  r.result_hash = r.series_hash = std::string(1, '0');
  return r;
}

inline std::int64_t count(store::Database& db, const std::string& sql) {
  auto q = db.prepare(sql);
  q.step();
  return q.getInt(0);
}

}  // namespace poreflow::testing
