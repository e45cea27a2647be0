// poreflowd against hostile clients (issue 23, section 1): a real daemon on loopback, raw
// sockets for what no well-behaved client sends. No request may end the process, starve the
// others or change what is stored; each refusal names what is wrong.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/DaemonProcess.hpp"

using namespace poreflow::testing;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

fs::path scratch() {
  return fs::temp_directory_path() / ("poreflow-hostile-" + std::to_string(::getpid()) + "-" +
                                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

/// What the daemon answers before closing, or within `seconds` ("" when nothing came).
std::string readAnswer(int fd, double seconds) {
  std::string out;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  char buf[8192];
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
    pollfd p{fd, POLLIN, 0};
    if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.find("\r\n\r\n") != std::string::npos && out.find("Content-Length") != std::string::npos) {
      const auto head_end = out.find("\r\n\r\n") + 4;
      const auto cl = out.find("Content-Length: ");
      if (cl < head_end && out.size() >= head_end + std::stoul(out.substr(cl + 16))) break;
    }
  }
  return out;
}

std::string exchange(int port, const std::string& request, const char* source = "127.0.0.1", double seconds = 10) {
  const int fd = connectFrom(port, source);
  ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  std::string answer = readAnswer(fd, seconds);
  ::close(fd);
  return answer;
}

int statusOf(const std::string& answer) { return answer.size() > 12 ? std::stoi(answer.substr(9, 3)) : 0; }

std::string host(const DaemonProcess& d) { return "Host: 127.0.0.1:" + std::to_string(d.port()) + "\r\n"; }

}  // namespace

// The table of hostile requests: each gets its status and a message naming what is wrong; the
// daemon lives on and the store is unchanged.
TEST(DaemonHostile, BadBytesAndOddFramingsAreRefusedByName) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data);
  const std::string h = host(d);
  const std::string json_type = "Content-Type: application/json\r\n";
  const auto post = [&](const std::string& path, const std::string& body) {
    return "POST " + path + " HTTP/1.1\r\n" + h + json_type + "Content-Length: " + std::to_string(body.size()) +
           "\r\n\r\n" + body;
  };
  struct Case {
    std::string what, request;
    int status;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"invalid UTF-8 in the path", "GET /%FF HTTP/1.1\r\n" + h + "\r\n", 400, "path"},
      {"invalid UTF-8 in a job id", "GET /api/v1/jobs/%FF HTTP/1.1\r\n" + h + "\r\n", 400, "UTF-8"},
      {"invalid UTF-8 in a sweep id", "GET /api/v1/sweeps/%FF HTTP/1.1\r\n" + h + "\r\n", 400, "UTF-8"},
      {"raw byte 0xFF in the path", "GET /api/v1/jobs/\xff HTTP/1.1\r\n" + h + "\r\n", 400, "path"},
      {"invalid UTF-8 in ?sweep", "GET /api/v1/jobs?sweep=%FF HTTP/1.1\r\n" + h + "\r\n", 400, "sweep:"},
      {"invalid UTF-8 in ?after", "GET /api/v1/events?after=%FF HTTP/1.1\r\n" + h + "\r\n", 400, "after:"},
      {"invalid UTF-8 in ?setup", "GET /api/v1/phase-diagram?setup=%FF%FE HTTP/1.1\r\n" + h + "\r\n", 400, "setup:"},
      {"a setup that is no hash", "GET /api/v1/froude?setup=../../etc HTTP/1.1\r\n" + h + "\r\n", 400,
       "16 lower-case hex"},
      {"invalid UTF-8 in ?e", "GET /api/v1/phase-diagram?e=%FF HTTP/1.1\r\n" + h + "\r\n", 400, "e:"},
      {"a newline forged into a metrics label", "GET /api/v1/jobs/7%0aporeflow_jobs HTTP/1.1\r\n" + h + "\r\n", 400,
       "path"},
      {"a malformed escape", "GET /api/v1/jobs/%G1 HTTP/1.1\r\n" + h + "\r\n", 400, "path"},
      {"invalid UTF-8 in a body",
       post("/api/v1/sweeps",
            "{\"name\":\"a\xff"
            "b\"}"),
       400, "UTF-8"},
      {"a UTF-16 body", post("/api/v1/sweeps", std::string("{\0}\0", 4)), 400, "UTF-8"},
      {"a retry body of null", post("/api/v1/jobs/1/retry", "null"), 400, "JSON object"},
      {"a retry body of []", post("/api/v1/jobs/1/retry", "[]"), 400, "JSON object"},
      {"a packing seed of -1", post("/api/v1/sweeps", R"({"name":"x","base":{"D_over_dp":3,"seeds":{"packing":-1}}})"),
       400, "seeds.packing"},
      {"a packing seed of 1.5",
       post("/api/v1/sweeps", R"({"name":"x","base":{"D_over_dp":3,"seeds":{"packing":1.5}}})"), 400, "seeds.packing"},
      {"a packing seed of \"abc\"",
       post("/api/v1/sweeps", R"({"name":"x","base":{"D_over_dp":3,"seeds":{"packing":"abc"}}})"), 400,
       "seeds.packing"},
      {"a packing seed of null",
       post("/api/v1/sweeps", R"({"name":"x","base":{"D_over_dp":3,"seeds":{"packing":null}}})"), 400, "seeds.packing"},
      {"a packing seed of 2^64",
       post("/api/v1/sweeps", R"({"name":"x","base":{"D_over_dp":3,"seeds":{"packing":18446744073709551616}}})"), 400,
       "seeds.packing"},
      {"a chunked body over the limit",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + json_type + "Transfer-Encoding: chunked\r\n\r\n200000\r\n" +
           std::string(0x200000, 'x') + "\r\n0\r\n\r\n",
       413, "larger than"},
      {"a Content-Length over the limit",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + json_type + "Content-Length: 99999999\r\n\r\n", 413, "larger than"},
      {"Transfer-Encoding: gzip",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + json_type + "Transfer-Encoding: gzip\r\n\r\n", 501, "chunked"},
      {"Content-Encoding: gzip",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + json_type + "Content-Encoding: gzip\r\nContent-Length: 2\r\n\r\n{}",
       415, "Content-Encoding"},
      {"two Content-Lengths",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + json_type + "Content-Length: 2\r\nContent-Length: 3\r\n\r\n{}", 400,
       "twice"},
      {"Content-Length with chunked",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + json_type + "Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n",
       400, "together"},
      {"a malformed chunk size",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + json_type + "Transfer-Encoding: chunked\r\n\r\nzz\r\n", 400,
       "hexadecimal"},
      {"oversized headers", "GET /api/v1/healthz HTTP/1.1\r\n" + h + "X-Big: " + std::string(20000, 'a') + "\r\n\r\n",
       431, "larger than"},
      {"NUL in a header", "GET /api/v1/healthz HTTP/1.1\r\n" + h + std::string("X-A: a\0b\r\n\r\n", 12), 400,
       "control"},
      {"a folded header", "GET /api/v1/healthz HTTP/1.1\r\n" + h + "X-A: a\r\n b\r\n\r\n", 400, "folded"},
      {"HTTP/2.0", "GET /api/v1/healthz HTTP/2.0\r\n" + h + "\r\n", 505, "HTTP/1.1"},
      {"no Host in HTTP/1.1", "GET /api/v1/healthz HTTP/1.1\r\n\r\n", 400, "Host"},
      {"a foreign Host (DNS rebinding)", "GET /api/v1/healthz HTTP/1.1\r\nHost: evil.example\r\n\r\n", 403, "Host"},
      {"a text/plain body (a cross-site form)",
       "POST /api/v1/sweeps HTTP/1.1\r\n" + h + "Content-Type: text/plain\r\nContent-Length: 2\r\n\r\n{}", 415,
       "Content-Type"},
      {"a cross-origin cancel", "POST /api/v1/sweeps/1/cancel HTTP/1.1\r\n" + h + "Origin: http://evil.example\r\n\r\n",
       403, "Origin"},
      {"Origin null", "POST /api/v1/sweeps/1/cancel HTTP/1.1\r\n" + h + "Origin: null\r\n\r\n", 403, "Origin"},
      {"Sec-Fetch-Site cross-site",
       "POST /api/v1/sweeps/1/cancel HTTP/1.1\r\n" + h + "Sec-Fetch-Site: cross-site\r\n\r\n", 403, "cross-site"},
      {"a method a route does not have", "DELETE /api/v1/jobs/1 HTTP/1.1\r\n" + h + "\r\n", 405, "GET"},
  };
  for (const Case& k : cases) {
    const std::string answer = exchange(d.port(), k.request);
    EXPECT_EQ(statusOf(answer), k.status) << k.what << ": " << answer.substr(0, 400);
    const auto body_at = answer.find("\r\n\r\n");
    const json e = json::parse(body_at == std::string::npos ? "" : answer.substr(body_at + 4), nullptr, false);
    ASSERT_TRUE(e.is_object() && e.contains("error")) << k.what << ": " << answer.substr(0, 400);
    EXPECT_NE(e["error"].get<std::string>().find(k.needle), std::string::npos) << k.what << ": " << e["error"];
  }
  // A POST with no Content-Length (curl -X POST) has an empty body, answered at once.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(statusOf(exchange(d.port(), "POST /api/v1/jobs/1/cancel HTTP/1.1\r\n" + h + "\r\n", "127.0.0.1", 5)), 404);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3.0);
  // The page's own origin and a loopback name may mutate.
  EXPECT_EQ(statusOf(exchange(d.port(),
                              "POST /api/v1/sweeps/1/cancel HTTP/1.1\r\nHost: localhost:" + std::to_string(d.port()) +
                                  "\r\nOrigin: http://localhost:" + std::to_string(d.port()) + "\r\n\r\n")),
            404);
  EXPECT_EQ(d.client().Get("/api/v1/healthz")->status, 200);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM sweeps") + scalar(data, "SELECT COUNT(*) FROM jobs"), 0);
  // The path never reaches the metrics' labels.
  const auto metrics = d.client().Get("/api/v1/metrics")->body;
  EXPECT_EQ(metrics.find("evil"), std::string::npos);
  // What the front refused before any route is counted by status, once per request.
  for (const char* refused :
       {"poreflow_http_refused_total{status=\"431\"} 1\n", "poreflow_http_refused_total{status=\"505\"} 1\n",
        "poreflow_http_refused_total{status=\"403\"} "})
    EXPECT_NE(metrics.find(refused), std::string::npos) << refused << metrics.substr(0, 600);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// Held connections, half-sent requests and event streams from one client cannot starve
// another: each client has its share, streams have their own pool, and a request that does not
// arrive whole in time gets a 408 and its connection back.
TEST(DaemonHostile, HeldConnectionsAndStreamsStarveNoOne) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data, {"--request-timeout", "1.5", "--idle-timeout", "1"});
  const std::string h = host(d);
  std::vector<int> idle;
  for (int k = 0; k < 40; ++k) idle.push_back(connectFrom(d.port(), "127.0.0.1"));
  int refused = 0;
  for (const int fd : idle) refused += statusOf(readAnswer(fd, 0.2)) == 503;
  EXPECT_EQ(refused, 8);  // 32 per client
  std::vector<int> streams;
  int streams_refused = 0;
  for (int k = 0; k < 10; ++k) {
    streams.push_back(connectFrom(d.port(), "127.0.0.3"));
    const std::string get = "GET /api/v1/events HTTP/1.1\r\n" + h + "\r\n";
    ::send(streams.back(), get.data(), get.size(), MSG_NOSIGNAL);
  }
  for (const int fd : streams) streams_refused += statusOf(readAnswer(fd, 0.3)) == 503;
  EXPECT_EQ(streams_refused, 2);  // 8 per client
  // Another client is served at once: health and the page.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(statusOf(exchange(d.port(), "GET /api/v1/healthz HTTP/1.1\r\n" + h + "\r\n", "127.0.0.2", 2)), 200);
  EXPECT_EQ(statusOf(exchange(d.port(), "GET / HTTP/1.1\r\n" + h + "\r\n", "127.0.0.2", 2)), 200);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  // A slow head (a byte every 0.3 s) gets a 408 at the request timeout, not a thread for ever.
  const int slow = connectFrom(d.port(), "127.0.0.4");
  std::string answer;
  const std::string head = "GET /api/v1/healthz HTTP/1.1\r\n" + h + "X-Slow: ";
  for (std::size_t k = 0; k < head.size() && answer.empty(); ++k) {
    ::send(slow, head.data() + k, 1, MSG_NOSIGNAL);
    answer = readAnswer(slow, 0.3);
  }
  EXPECT_EQ(statusOf(answer), 408) << answer;
  ::close(slow);
  // The held idle connections are closed by the daemon after the timeout; the client's share
  // is then free again.
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  for (const int fd : idle) ::close(fd);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(statusOf(exchange(d.port(), "GET /api/v1/healthz HTTP/1.1\r\n" + h + "\r\n", "127.0.0.1", 2)), 200);
  for (const int fd : streams) ::close(fd);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// A second daemon on a port in use is refused with exit 2 and a message, instead of splitting
// the clients between two stores; the first serves on.
TEST(DaemonHostile, ASecondDaemonOnAPortInUseExits2) {
  const fs::path data = scratch() / "data";
  DaemonProcess first(data);
  const std::string listen = "127.0.0.1:" + std::to_string(first.port());
  const std::string log = (scratch() / "second.log").string();
  const std::string command = std::string(POREFLOWD_BINARY) + " --listen " + listen + " --data " +
                              (scratch() / "other").string() + " --workers 1 2>" + log;
  const int status = std::system(command.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(DaemonProcess::slurp(log).find("already in use"), std::string::npos) << DaemonProcess::slurp(log);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(body(first.client().Get("/api/v1/healthz"))["status"], "ok");
  EXPECT_EQ(first.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// A bad option is refused by name with exit 2, before anything is stored.
TEST(DaemonHostile, BadOptionsExit2NamingTheOption) {
  const fs::path data = scratch() / "data";
  fs::create_directories(scratch());
  const std::string log = (scratch() / "options.log").string();
  for (const auto& [options, named] :
       std::vector<std::pair<std::string, std::string>>{{"--worker-nice 20", "--worker-nice"},
                                                        {"--worker-nice -1", "--worker-nice"},
                                                        {"--token ''", "--token"},
                                                        {"--data ''", "--data"},
                                                        {"--workers 0", "--workers"},
                                                        {"--frobnicate", "--frobnicate"}}) {
    const std::string command = std::string(POREFLOWD_BINARY) + " --listen 127.0.0.1:0 " +
                                (options.rfind("--data", 0) == 0 ? "" : "--data " + data.string() + " ") + options +
                                " 2>" + log;
    const int status = std::system(command.c_str());
    EXPECT_EQ(WEXITSTATUS(status), 2) << options;
    EXPECT_NE(DaemonProcess::slurp(log).find(named), std::string::npos) << options << ": " << DaemonProcess::slurp(log);
  }
  EXPECT_FALSE(fs::exists(data / "poreflow.sqlite"));
  fs::remove_all(data.parent_path());
}

// Junk paths do not grow /metrics: an unknown route is one label. Once each route these requests
// reach has its series, 400 more requests add only digits to their counts (a new series is over
// 1 kB: 13 histogram lines). The start-up probe's /healthz is counted by another thread, after
// its answer: the first /metrics may come before it, so the baseline waits for it.
TEST(DaemonHostile, JunkPathsDoNotGrowTheMetrics) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data);
  auto c = d.client();
  c.Get("/junk/first/x");
  c.Get("/api/v1/jobs/0");
  std::string before;
  for (int k = 0; k < 200; ++k) {
    before = c.Get("/api/v1/metrics")->body;
    if (before.find("route=\"/api/v1/healthz\"") != std::string::npos &&
        before.find("route=\"/api/v1/metrics\"") != std::string::npos)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (int k = 0; k < 300; ++k) c.Get("/junk/" + std::to_string(k) + "/x");
  for (int k = 0; k < 100; ++k) c.Get("/api/v1/jobs/" + std::to_string(k));
  const std::string after = c.Get("/api/v1/metrics")->body;
  EXPECT_LT(after.size(), before.size() + 600) << before << "\n---\n" << after;
  EXPECT_EQ(after.find("/junk"), std::string::npos);
  EXPECT_NE(after.find("route=\"/api/v1/jobs/{id}\""), std::string::npos);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// With --token, a mutation without it is refused from its head, before the body is sent; an
// --allow-origin page may mutate.
TEST(DaemonHostile, TheTokenIsCheckedBeforeTheBodyAndAllowedOriginsMutate) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data, {"--token", "s3cret", "--allow-origin", "http://lab.example:9000"});
  const std::string h = host(d);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(statusOf(exchange(d.port(),
                              "POST /api/v1/sweeps HTTP/1.1\r\n" + h +
                                  "Content-Type: application/json\r\nContent-Length: 500\r\n\r\n",
                              "127.0.0.1", 5)),
            401);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.5);
  EXPECT_EQ(statusOf(exchange(d.port(), "POST /api/v1/jobs/1/cancel HTTP/1.1\r\n" + h +
                                            "Origin: http://lab.example:9000\r\nAuthorization: Bearer s3cret\r\n\r\n")),
            404);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// GET /sweeps is paged with its total and filtered by name; DELETE /sweeps/{id} removes a sweep
// and cancels the jobs only it held, keeping the jobs (and results) another sweep shares.
TEST(DaemonHostile, SweepsArePagedFilteredAndDeletedKeepingSharedJobs) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data, {"--workers", "1"});
  auto c = d.client();
  const auto sweepOf = [](const std::string& name, std::vector<double> D) {
    return json{{"name", name},
                {"base", {{"Lz_mm", 3}, {"bed_height_mm", 1}, {"window", {{"t_max_s", 0.02}, {"arrest_s", 0.01}}}}},
                {"grid", {{"D_over_dp", D}}}}
        .dump();
  };
  ASSERT_EQ(c.Post("/api/v1/sweeps", sweepOf("alpha one", {2.0, 2.1}), "application/json")->status, 201);
  ASSERT_EQ(c.Post("/api/v1/sweeps", sweepOf("beta", {2.1, 2.2, 2.3}), "application/json")->status, 201);
  ASSERT_EQ(c.Post("/api/v1/sweeps", sweepOf("alpha two", {2.4}), "application/json")->status, 201);
  const json page = body(c.Get("/api/v1/sweeps?limit=2&offset=1"));
  EXPECT_EQ(page["total"], 3);
  ASSERT_EQ(page["sweeps"].size(), 2u);
  EXPECT_EQ(page["sweeps"][0]["name"], "beta");
  EXPECT_EQ(body(c.Get("/api/v1/sweeps?name=alpha"))["total"], 2);
  EXPECT_EQ(body(c.Get("/api/v1/jobs?limit=1"))["total"], 5);
  EXPECT_EQ(c.Get("/api/v1/sweeps?limit=0")->status, 400);
  // beta holds 2.1 with alpha one: deleting beta cancels (at most) 2.2 and 2.3, never 2.1.
  const auto deleted = c.Delete("/api/v1/sweeps/2");
  ASSERT_EQ(deleted->status, 200) << deleted->body;
  EXPECT_LE(json::parse(deleted->body)["cancelled"].get<int>(), 2);
  EXPECT_EQ(c.Get("/api/v1/sweeps/2")->status, 404);
  EXPECT_EQ(c.Delete("/api/v1/sweeps/2")->status, 404);
  EXPECT_EQ(body(c.Get("/api/v1/sweeps"))["total"], 2);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM jobs"), 5);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM sweep_jobs WHERE sweep_id = 2"), 0);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM jobs WHERE D_over_dp = 2.1 AND state = 'cancelled'"), 0);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}

// A store that takes no write (a full disk, an I/O error; here a trigger that refuses the health
// row's write, as SQLite refuses a write to a full disk) makes /healthz a 503 with the store's
// error instead of "ok" while every job's write fails; once writes pass again it is ok.
TEST(DaemonHostile, HealthzFailsWhileTheStoreTakesNoWrite) {
  const fs::path data = scratch() / "data";
  DaemonProcess d(data);
  auto c = d.client();
  EXPECT_EQ(c.Get("/api/v1/healthz")->status, 200);
  EXPECT_EQ(scalar(data, "SELECT COUNT(*) FROM daemon_runs"), 1);
  {
    poreflow::store::Database db((data / "poreflow.sqlite").string(), poreflow::store::Database::Mode::ReadWrite);
    db.exec(
        "CREATE TRIGGER refuse_writes BEFORE UPDATE ON daemon_runs BEGIN SELECT RAISE(ABORT, 'disk I/O error'); END");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2200));  // past the probe's 2 s
  const auto failing = c.Get("/api/v1/healthz");
  EXPECT_EQ(failing->status, 503);
  EXPECT_EQ(body(failing)["status"], "failing");
  EXPECT_NE(body(failing)["error"].get<std::string>().find("disk I/O error"), std::string::npos) << failing->body;
  {
    poreflow::store::Database db((data / "poreflow.sqlite").string(), poreflow::store::Database::Mode::ReadWrite);
    db.exec("DROP TRIGGER refuse_writes");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2200));
  EXPECT_EQ(c.Get("/api/v1/healthz")->status, 200);
  EXPECT_EQ(d.kill(SIGTERM), 0);
  fs::remove_all(data.parent_path());
}
