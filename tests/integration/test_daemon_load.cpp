// poreflowd under load: 16 concurrent clients submitting sweeps, polling jobs and sweeps and
// querying the diagram while the worker simulates. Every answer is the expected one, none is a
// 5xx or "database is locked", and the store holds exactly what was submitted.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>

#include "orchestrator/store/Database.hpp"
#include "tests/integration/DaemonProcess.hpp"

using namespace poreflow;
using poreflow::testing::DaemonProcess;
using json = nlohmann::json;
namespace fs = std::filesystem;

TEST(DaemonLoad, ConcurrentClientsWhileTheWorkerSimulates) {
  const fs::path root = fs::temp_directory_path() / ("poreflowd-load-" + std::to_string(::getpid()));
  fs::remove_all(root);
  DaemonProcess d(root / "data");
  const json base = json::parse(R"({"Lz_mm": 3, "bed_height_mm": 2, "window": {"t_max_s": 0.05, "arrest_s": 0.02}})");
  constexpr int kClients = 16, kRounds = 25;
  std::atomic<int> submitted{0};
  std::mutex m;
  std::map<int, int> statuses;  // status -> count
  std::vector<std::string> bad;
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c)
    clients.emplace_back([&, c] {
      auto http = d.client();
      for (int r = 0; r < kRounds; ++r) {
        int expected = 200;
        auto request = [&]() -> httplib::Result {
          switch (r % 5) {
            case 0: {  // a sweep of two new points (distinct per client and round)
              const double d0 = 0.001 * (c * kRounds + r);
              const json s = {{"name", "load"}, {"base", base}, {"grid", {{"D_over_dp", {2.0 + d0, 2.5 + d0}}}}};
              expected = 201;
              return http.Post("/api/v1/sweeps", s.dump(), "application/json");
            }
            case 1:
              return http.Get("/api/v1/jobs?limit=50&offset=" + std::to_string(r));
            case 2:
              expected = -1;
              return http.Get("/api/v1/jobs/" + std::to_string(1 + r));  // 200 or 404
            case 3:
              return http.Get("/api/v1/phase-diagram?x=D_over_dp&y=mu_s");
            default:
              return http.Get("/api/v1/sweeps");
          }
        };
        const httplib::Result res = request();
        std::lock_guard lock(m);
        if (!res) {
          bad.push_back("no answer: " + httplib::to_string(res.error()));
          continue;
        }
        ++statuses[res->status];
        const bool ok = expected == -1 ? (res->status == 200 || res->status == 404) : res->status == expected;
        if (!ok || res->body.find("locked") != std::string::npos)
          bad.push_back(std::to_string(res->status) + ": " + res->body.substr(0, 200));
        if (r % 5 == 0 && res->status == 201) ++submitted;
      }
    });
  for (auto& t : clients) t.join();
  for (const auto& b : bad) ADD_FAILURE() << b;
  for (const auto& [status, n] : statuses) EXPECT_LT(status, 500) << n << " answers " << status;
  EXPECT_EQ(submitted.load(), kClients * kRounds / 5);
  EXPECT_EQ(d.client().Get("/api/v1/healthz")->status, 200);
  // SIGTERM while the worker runs a job (wait for one to be running, if the clients were quick).
  for (int k = 0; k < 300; ++k) {
    const auto r = d.client().Get("/api/v1/jobs?state=running");
    if (r && json::parse(r->body)["jobs"].size() == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(d.kill(SIGTERM), 0);
  EXPECT_EQ(d.log().find("locked"), std::string::npos) << d.log();
  store::Database db((root / "data" / "poreflow.sqlite").string(), store::Database::Mode::ReadOnly);
  auto q = db.prepare(
      "SELECT (SELECT COUNT(*) FROM sweeps), (SELECT COUNT(*) FROM jobs), (SELECT COUNT(*) FROM sweep_jobs)");
  q.step();
  EXPECT_EQ(q.getInt(0), kClients * kRounds / 5);
  EXPECT_EQ(q.getInt(1), 2 * kClients * kRounds / 5);
  EXPECT_EQ(q.getInt(2), 2 * kClients * kRounds / 5);
  q.run();
  // SIGTERM came while the worker ran a job: it went back to the queue, none is left running,
  // and the stopped attempt kept the simulated time it reached.
  auto states = db.prepare(
      "SELECT (SELECT COUNT(*) FROM jobs WHERE state = 'running'), "
      "(SELECT COUNT(*) FROM attempts WHERE outcome = 'stopped'), "
      "(SELECT COUNT(*) FROM attempts WHERE outcome IS NULL)");
  states.step();
  EXPECT_EQ(states.getInt(0), 0);
  EXPECT_EQ(states.getInt(1), 1);
  EXPECT_EQ(states.getInt(2), 0);
  states.run();
  fs::remove_all(root);
}
