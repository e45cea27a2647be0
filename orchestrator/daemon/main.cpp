// poreflowd: the study service. Keeps the SQLite queue in DATA/poreflow.sqlite and the jobs'
// directories in DATA/jobs/<id>, runs jobs on worker threads with the embedded engine and
// answers the HTTP/JSON API under /api/v1.
#include <fcntl.h>
#include <httplib.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include "engine/core/Error.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/experiment/JobSpec.hpp"
#include "orchestrator/api/EngineSpeed.hpp"
#include "orchestrator/api/HttpServer.hpp"
#include "orchestrator/api/Metrics.hpp"
#include "orchestrator/api/Routes.hpp"
#include "orchestrator/cli/Options.hpp"
#include "orchestrator/diagram/PhaseDiagram.hpp"
#include "orchestrator/queue/JobQueue.hpp"
#include "orchestrator/store/Migrations.hpp"
#include "orchestrator/workers/WorkerPool.hpp"

namespace fs = std::filesystem;
using namespace poreflow;

namespace {

constexpr const char* kUsage =
    "usage: poreflowd [--listen HOST:PORT] [--data DIR] [--workers N] [--threads-per-job T] [--token T]\n"
    "                 [--checkpoint-every S] [--progress-every S] [--worker-nice N] [--allow-host NAME]\n"
    "                 [--allow-origin ORIGIN] [--max-connections N] [--max-client-connections N]\n"
    "                 [--max-streams N] [--idle-timeout S] [--request-timeout S] [--no-fill-reuse]\n"
    "                 | --routes\n"
    "The study service: a SQLite queue of jobs in DIR/poreflow.sqlite (default ./data), run on N\n"
    "worker threads (default: one per CPU this process may use) of T engine threads each\n"
    "(N x T <= the CPUs), and the HTTP/JSON API under /api/v1 on HOST:PORT (default\n"
    "127.0.0.1:8080; port 0 picks a free one). The URL it serves is written to DIR/poreflowd.url.\n"
    "With --token (or the environment's POREFLOW_TOKEN), every POST needs\n"
    "Authorization: Bearer <token>. SIGTERM or SIGINT checkpoints the running jobs, returns them\n"
    "to the queue and exits 0. Running jobs checkpoint every S wall seconds (default 60); a\n"
    "daemon killed outright resumes them from there when it starts again. Their progress (and\n"
    "heartbeat) is stored every --progress-every wall seconds (default 2). The workers run at\n"
    "nice --worker-nice (default 10, in [0, 19]) so that the API answers while they hold every CPU.\n"
    "Each settled fill is kept in DIR/fills by the hash of its inputs, and a job of the same fill\n"
    "(one that differs only in what acts from the release: the window, model, t_c_s, reinsert; with\n"
    "a plate speed, U0 and the window where U0 t_max is the same) starts from it at the release,\n"
    "with the same result; --no-fill-reuse fills every job anew and keeps nothing.\n"
    "The HTTP side (docs/service.md, Limits): at most N connections in all (default 256) and per\n"
    "client address (32), at most N event streams (64; 8 per client); a request must arrive whole\n"
    "within --request-timeout (10 s), a kept-alive connection idle for --idle-timeout (5 s) closes.\n"
    "Requests whose Host is not the listening address (or an --allow-host NAME), and mutations\n"
    "from another origin than the page's own (or an --allow-origin ORIGIN), are refused with 403.\n"
    "--routes prints the routes served and exits.\n"
    "Exit status: 0 stopped cleanly; 1 the store failed; 2 bad usage, DIR in use by another\n"
    "poreflowd, or the address in use.\n";

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop = true; }

struct Config {
  std::string host = "127.0.0.1";
  int port = 8080;
  fs::path data_dir = "data";
  workers::PoolConfig pool;
  api::HttpLimits http;
};

int positiveInt(const std::string& option, const std::string& value) {
  const long long n = cli::integerOption(option, value);
  if (n < 1 || n > 100000) throw engine::InputError(option + " must lie in [1, 100000] (got " + value + ")");
  return static_cast<int>(n);
}

double positiveSeconds(const std::string& option, const std::string& value) {
  const double s = cli::numberOption(option, value);
  if (!(s > 0 && s <= 3600)) throw engine::InputError(option + " must lie in (0, 3600] seconds (got " + value + ")");
  return s;
}

/// The HTTP options (HttpServer.hpp); false when `a` is none of them.
bool httpOption(Config& c, const std::vector<std::string>& args, std::size_t& k) {
  const std::string& a = args[k];
  if (a == "--allow-host") c.http.allowed_hosts.push_back(cli::optionValue(args, k));
  else if (a == "--allow-origin") c.http.allowed_origins.push_back(cli::optionValue(args, k));
  else if (a == "--max-connections") c.http.max_connections = positiveInt(a, cli::optionValue(args, k));
  else if (a == "--max-client-connections")
    c.http.max_connections_per_client = positiveInt(a, cli::optionValue(args, k));
  else if (a == "--max-streams") {
    c.http.max_streams = positiveInt(a, cli::optionValue(args, k));
    c.http.max_streams_per_client = std::min(c.http.max_streams_per_client, c.http.max_streams);
  } else if (a == "--idle-timeout") c.http.idle_timeout_s = positiveSeconds(a, cli::optionValue(args, k));
  else if (a == "--request-timeout") c.http.request_timeout_s = positiveSeconds(a, cli::optionValue(args, k));
  else return false;
  if ((a == "--allow-host" || a == "--allow-origin") && args[k].empty())
    throw engine::InputError(a + " must not be empty");
  return true;
}

Config parseArgs(int argc, char** argv) {
  Config c;
  c.pool.workers = engine::usableCpus();
  if (const char* t = std::getenv("POREFLOW_TOKEN")) c.http.token = t;
  std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    if (a == "--listen") {
      const std::string v = cli::optionValue(args, k);
      const auto colon = v.rfind(':');
      if (colon == std::string::npos) throw engine::InputError("--listen: HOST:PORT (got '" + v + "')");
      c.host = v.substr(0, colon);
      const long long port = cli::integerOption(a, v.substr(colon + 1));
      if (port < 0 || port > 65535) throw engine::InputError("--listen: the port must lie in [0, 65535]");
      c.port = static_cast<int>(port);
    } else if (a == "--data") {
      c.data_dir = cli::optionValue(args, k);
      if (c.data_dir.empty()) throw engine::InputError("--data must name a directory (got an empty path)");
    } else if (a == "--workers") c.pool.workers = static_cast<int>(cli::integerOption(a, cli::optionValue(args, k)));
    else if (a == "--threads-per-job")
      c.pool.threads_per_job = static_cast<int>(cli::integerOption(a, cli::optionValue(args, k)));
    else if (a == "--token") {
      c.http.token = cli::optionValue(args, k);
      if (c.http.token.empty()) throw engine::InputError("--token must not be empty (leave it out for no token)");
    } else if (a == "--progress-every") {
      c.pool.heartbeat_every_s = cli::numberOption(a, cli::optionValue(args, k));
      if (c.pool.heartbeat_every_s <= 0 || c.pool.heartbeat_every_s > 60)
        throw engine::InputError("--progress-every must lie in (0, 60] (seconds)");
    } else if (a == "--worker-nice") {
      const long long nice = cli::integerOption(a, cli::optionValue(args, k));
      if (nice < 0 || nice > 19)
        throw engine::InputError("--worker-nice must lie in [0, 19] (got " + std::to_string(nice) + ")");
      c.pool.worker_nice = static_cast<int>(nice);
    } else if (a == "--checkpoint-every") {
      c.pool.checkpoint_every_s = cli::numberOption(a, cli::optionValue(args, k));
      if (c.pool.checkpoint_every_s <= 0) throw engine::InputError("--checkpoint-every must be > 0 (seconds)");
    } else if (a == "--no-fill-reuse") {
      c.pool.reuse_fills = false;
    } else if (!httpOption(c, args, k)) throw engine::InputError("unknown option '" + a + "'");
  }
  c.pool.data_dir = c.data_dir;
  workers::checkCores(c.pool);
  return c;
}

std::string newBootId() {
  std::random_device rd;
  const auto t = static_cast<unsigned long long>(std::chrono::system_clock::now().time_since_epoch().count());
  char buf[40];
  std::snprintf(buf, sizeof buf, "%08x%08llx", rd(), t & 0xffffffffULL);
  return buf;
}

/// One daemon per data directory: a second is refused at once.
int lockDataDir(const fs::path& dir) {
  const int fd = ::open((dir / "poreflowd.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0 || ::flock(fd, LOCK_EX | LOCK_NB) != 0)
    throw engine::InputError("the data directory " + dir.string() + " is in use by another poreflowd");
  return fd;
}

int serve(const Config& c) {
  if (fs::exists(c.data_dir) && !fs::is_directory(c.data_dir))
    throw engine::InputError("--data " + c.data_dir.string() + " is not a directory");
  std::error_code made;
  fs::create_directories(c.data_dir / "jobs", made);
  if (made)
    throw engine::InputError("--data " + c.data_dir.string() + ": cannot make the directory: " + made.message());
  const int lock_fd = lockDataDir(c.data_dir);
  api::HttpServer server(c.http);  // bound before any job is claimed: a refused address changes nothing
  const int port = server.bindListener(c.host, c.port);
  const std::string db_path = (c.data_dir / "poreflow.sqlite").string();
  store::Database writer(db_path, store::Database::Mode::ReadWrite);
  const int version = store::migrate(writer);
  queue::JobQueue queue(writer, newBootId());
  const int lost = queue.requeueLost();
  if (const auto refused = queue.probeWrite(0.0))  // this run's row; a store that takes no write says so now
    std::fprintf(stderr, "poreflowd: the store takes no write: %s\n", refused->c_str());
  queue.backfillStudySetups([](const nlohmann::json& spec) -> std::optional<std::pair<std::string, nlohmann::json>> {
    try {
      const auto s = engine::experiment::parseJobSpec(spec);
      return std::pair{s.study_setup_hash, s.study_setup};
    } catch (const engine::InputError&) {
      return std::nullopt;  // a spec this version refuses stays out of every setup's diagram
    }
  });
  workers::WorkerPool pool(c.pool, queue);

  diagram::PhaseDiagram diagram(c.data_dir);
  api::Metrics metrics;
  server.onRefused([&metrics](int status) { metrics.refused(status); });
  api::EngineSpeed speed(c.pool.threads_per_job);
  api::Services services{&queue,     &pool,   &diagram,     &metrics,       &server.streams(),     &speed,
                         c.data_dir, db_path, c.http.token, c.pool.workers, c.pool.threads_per_job};
  api::registerRoutes(server, services);
  const std::string url = "http://" + c.host + ":" + std::to_string(port) + "/";
  std::ofstream(c.data_dir / "poreflowd.url") << url << "\n";
  std::fprintf(stderr,
               "poreflowd: serving %s (data %s, schema v%d, %d worker(s) x %d thread(s), %d lost job(s) requeued)\n",
               url.c_str(), c.data_dir.c_str(), version, c.pool.workers, c.pool.threads_per_job, lost);
  std::thread http([&] { server.serveConnections(); });
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::fputs("poreflowd: stopping: checkpointing the running jobs\n", stderr);
  api::closeEventStreams(services);
  server.stopServing();
  http.join();
  pool.stop();
  fs::remove(c.data_dir / "poreflowd.url");
  ::close(lock_fd);
  std::fputs("poreflowd: stopped\n", stderr);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int k = 1; k < argc; ++k)
    if (std::string(argv[k]) == "--help" || std::string(argv[k]) == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (std::string(argv[k]) == "--routes") {
      for (const auto& r : api::describeRoutes()) std::printf("%s %s\n", r.method.c_str(), r.path.c_str());
      return 0;
    }
  std::signal(SIGTERM, onSignal);
  std::signal(SIGINT, onSignal);
  std::signal(SIGPIPE, SIG_IGN);
  try {
    return serve(parseArgs(argc, argv));
  } catch (const engine::InputError& e) {
    std::fprintf(stderr, "poreflowd: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "poreflowd: %s\n", e.what());
    return 1;
  }
}
