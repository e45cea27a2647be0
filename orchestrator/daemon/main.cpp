// poreflowd: the study service. Keeps the SQLite queue in DATA/poreflow.sqlite and the jobs'
// directories in DATA/jobs/<id>, runs jobs on worker threads with the embedded engine and
// answers the HTTP/JSON API under /api/v1.
#include <httplib.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <fcntl.h>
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
    "                 [--checkpoint-every S] [--progress-every S]\n"
    "The study service: a SQLite queue of jobs in DIR/poreflow.sqlite (default ./data), run on N\n"
    "worker threads (default: one per CPU this process may use) of T engine threads each\n"
    "(N x T <= the CPUs), and the HTTP/JSON API under /api/v1 on HOST:PORT (default\n"
    "127.0.0.1:8080; port 0 picks a free one). The URL it serves is written to DIR/poreflowd.url.\n"
    "With --token (or the environment's POREFLOW_TOKEN), every POST needs\n"
    "Authorization: Bearer <token>. SIGTERM or SIGINT checkpoints the running jobs, returns them\n"
    "to the queue and exits 0. Running jobs checkpoint every S wall seconds (default 60); a\n"
    "daemon killed outright resumes them from there when it starts again. Their progress (and\n"
    "heartbeat) is stored every --progress-every wall seconds (default 2).\n"
    "Exit status: 0 stopped cleanly; 1 the store failed; 2 bad usage, or DIR in use by another poreflowd.\n";

std::atomic<bool> g_stop{false};

/// httplib listens with a backlog of 5 (compiled into Debian's library): a burst of clients
/// beyond it loses connections. listen() again on the bound socket widens it (Linux updates the
/// backlog of a listening socket).
class Server : public httplib::Server {
 public:
  void widenBacklog(int backlog) { ::listen(svr_sock_, backlog); }
};
void onSignal(int) { g_stop = true; }

struct Config {
  std::string host = "127.0.0.1";
  int port = 8080;
  fs::path data_dir = "data";
  workers::PoolConfig pool;
  std::string token;
};

Config parseArgs(int argc, char** argv) {
  Config c;
  c.pool.workers = engine::usableCpus();
  if (const char* t = std::getenv("POREFLOW_TOKEN")) c.token = t;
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
    } else if (a == "--data") c.data_dir = cli::optionValue(args, k);
    else if (a == "--workers") c.pool.workers = static_cast<int>(cli::integerOption(a, cli::optionValue(args, k)));
    else if (a == "--threads-per-job")
      c.pool.threads_per_job = static_cast<int>(cli::integerOption(a, cli::optionValue(args, k)));
    else if (a == "--token") c.token = cli::optionValue(args, k);
    else if (a == "--progress-every") {
      c.pool.heartbeat_every_s = cli::numberOption(a, cli::optionValue(args, k));
      if (c.pool.heartbeat_every_s <= 0 || c.pool.heartbeat_every_s > 60)
        throw engine::InputError("--progress-every must lie in (0, 60] (seconds)");
    } else if (a == "--checkpoint-every") {
      c.pool.checkpoint_every_s = cli::numberOption(a, cli::optionValue(args, k));
      if (c.pool.checkpoint_every_s <= 0) throw engine::InputError("--checkpoint-every must be > 0 (seconds)");
    }
    else throw engine::InputError("unknown option '" + a + "'");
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
  fs::create_directories(c.data_dir / "jobs");
  const int lock_fd = lockDataDir(c.data_dir);
  const std::string db_path = (c.data_dir / "poreflow.sqlite").string();
  store::Database writer(db_path, store::Database::Mode::ReadWrite);
  const int version = store::migrate(writer);
  queue::JobQueue queue(writer, newBootId());
  const int lost = queue.requeueLost();
  workers::WorkerPool pool(c.pool, queue);

  Server server;
  diagram::PhaseDiagram diagram(c.data_dir);
  api::Metrics metrics;
  api::Services services{&queue, &pool, &diagram, &metrics, c.data_dir, db_path, c.token, c.pool.workers,
                         c.pool.threads_per_job};
  // Event streams hold a thread each: room for them beside the requests.
  server.new_task_queue = [] { return new httplib::ThreadPool(32); };
  api::registerRoutes(server, services);
  const int port = c.port == 0 ? server.bind_to_any_port(c.host) : (server.bind_to_port(c.host, c.port) ? c.port : -1);
  if (port < 0) throw engine::InputError("cannot listen on " + c.host + ":" + std::to_string(c.port));
  server.widenBacklog(512);
  const std::string url = "http://" + c.host + ":" + std::to_string(port) + "/";
  std::ofstream(c.data_dir / "poreflowd.url") << url << "\n";
  std::fprintf(stderr, "poreflowd: serving %s (data %s, schema v%d, %d worker(s) x %d thread(s), %d lost job(s) requeued)\n",
               url.c_str(), c.data_dir.c_str(), version, c.pool.workers, c.pool.threads_per_job, lost);
  std::thread http([&] { server.listen_after_bind(); });
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::fputs("poreflowd: stopping: checkpointing the running jobs\n", stderr);
  api::closeEventStreams(services);
  server.stop();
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
