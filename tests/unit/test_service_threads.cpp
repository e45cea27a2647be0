// The daemon's threads in one process, for the sanitizer builds (CMakePresets.json: tsan, asan):
// the queue, two workers running real (tiny) jobs, and the HTTP server answering clients on
// several threads at once, on a real SQLite file. The same pieces as poreflowd (daemon/main.cpp)
// without the process around them.
#include <gtest/gtest.h>
#include <httplib.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "engine/core/ThreadPool.hpp"
#include "orchestrator/api/Metrics.hpp"
#include "orchestrator/api/Routes.hpp"
#include "orchestrator/diagram/PhaseDiagram.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/store/Migrations.hpp"
#include "orchestrator/workers/WorkerPool.hpp"

using namespace poreflow;
using json = nlohmann::json;
namespace fs = std::filesystem;

TEST(ServiceThreads, WorkersAndHttpThreadsShareTheStore) {
  const fs::path data = fs::temp_directory_path() / ("poreflow-threads-" + std::to_string(::getpid()));
  fs::remove_all(data);
  fs::create_directories(data / "jobs");
  const std::string db_path = (data / "poreflow.sqlite").string();
  store::Database writer(db_path, store::Database::Mode::ReadWrite);
  store::migrate(writer);
  queue::JobQueue queue(writer, "test-boot");
  workers::PoolConfig config;
  config.data_dir = data;
  config.workers = std::min(2, engine::usableCpus());
  config.heartbeat_every_s = 0.05;
  config.checkpoint_every_s = 0.2;
  config.idle_poll_s = 0.05;
  workers::WorkerPool pool(config, queue);
  diagram::PhaseDiagram diagram(data);
  api::Metrics metrics;
  api::Services services{&queue, &pool, &diagram, &metrics, nullptr, nullptr, data, db_path, "", config.workers, 1};
  httplib::Server server;
  api::registerRoutes(server, services);
  const int port = server.bind_to_any_port("127.0.0.1");
  std::thread http([&] { server.listen_after_bind(); });

  httplib::Client client("127.0.0.1", port);
  const json sweep = {
      {"name", "threads"},
      {"base", {{"Lz_mm", 3}, {"bed_height_mm", 1}, {"window", {{"t_max_s", 0.02}, {"arrest_s", 0.01}}}}},
      {"grid", {{"D_over_dp", {2.0, 2.1}}}}};
  const auto posted = client.Post("/api/v1/sweeps", sweep.dump(), "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 201) << posted->body;
  // Clients on four threads read while the workers write.
  std::atomic<bool> stop{false};
  std::atomic<int> failures{0};
  std::vector<std::thread> readers;
  for (int k = 0; k < 4; ++k)
    readers.emplace_back([&, k] {
      httplib::Client c("127.0.0.1", port);
      const char* paths[] = {"/api/v1/jobs/1", "/api/v1/sweeps/1", "/api/v1/phase-diagram?x=D_over_dp&y=mu_s",
                             "/api/v1/metrics"};
      while (!stop) {
        const auto r = c.Get(paths[k]);
        if (!r || r->status != 200) ++failures;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));  // leave the CPUs to the workers
      }
    });
  bool done = false;
  for (int k = 0; k < 1200 && !done; ++k) {  // up to 120 s (a sanitizer build runs ~10x slower)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const auto r = client.Get("/api/v1/sweeps/1");
    done = r && json::parse(r->body)["counts"]["done"] == 2;
  }
  stop = true;
  for (auto& t : readers) t.join();
  api::closeEventStreams(services);
  server.stop();
  http.join();
  pool.stop();
  EXPECT_TRUE(done);
  EXPECT_EQ(failures.load(), 0);
  auto q = writer.prepare("SELECT COUNT(*) FROM results");
  q.step();
  EXPECT_EQ(q.getInt(0), 2);
  q.run();
  fs::remove_all(data);
}
