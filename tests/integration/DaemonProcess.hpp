#pragma once
// A real poreflowd process on loopback for the integration tests: started with fork/exec on a
// data directory, reached by HTTP, stopped with SIGTERM or killed with SIGKILL.
#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "orchestrator/store/Database.hpp"

namespace poreflow::testing {

namespace fs = std::filesystem;

class DaemonProcess {
 public:
  explicit DaemonProcess(fs::path data, std::vector<std::string> extra = {})
      : m_data(std::move(data)), m_extra(std::move(extra)) {
    start();
  }
  ~DaemonProcess() {
    if (m_pid > 0) kill(SIGKILL);
  }

  void start() {
    fs::create_directories(m_data);
    fs::remove(m_data / "poreflowd.url");
    std::vector<std::string> args = {POREFLOWD_BINARY, "--listen", "127.0.0.1:0", "--data", m_data.string(),
                                     "--workers",      "1"};
    args.insert(args.end(), m_extra.begin(), m_extra.end());
    const std::string log = (m_data / "poreflowd.log").string();
    m_pid = ::fork();
    if (m_pid == 0) {
      std::freopen(log.c_str(), "a", stderr);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      std::_Exit(127);
    }
    for (int k = 0; k < 300; ++k) {  // up to 30 s for the URL file and a healthy answer
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      std::ifstream f(m_data / "poreflowd.url");
      std::string url;
      if (!(f >> url)) continue;
      const auto colon = url.rfind(':');
      m_port = std::stoi(url.substr(colon + 1));
      if (auto r = client().Get("/api/v1/healthz"); r && r->status == 200) return;
    }
    throw std::runtime_error("poreflowd did not start: " + slurp(log));
  }

  /// Sends the signal and waits for the exit; returns the exit status (or 128 + signal).
  int kill(int sig) {
    ::kill(m_pid, sig);
    int status = 0;
    ::waitpid(m_pid, &status, 0);
    m_pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", m_port);
    c.set_read_timeout(30, 0);
    return c;
  }
  int port() const { return m_port; }
  const fs::path& data() const { return m_data; }
  std::string log() const { return slurp(m_data / "poreflowd.log"); }

  static std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }

 private:
  fs::path m_data;
  std::vector<std::string> m_extra;
  pid_t m_pid = -1;
  int m_port = 0;
};

/// One number from the daemon's store, read on a connection of the test's own.
inline std::int64_t scalar(const fs::path& data, const std::string& sql) {
  store::Database db((data / "poreflow.sqlite").string(), store::Database::Mode::ReadOnly);
  auto q = db.prepare(sql);
  q.step();
  return q.getInt(0);
}

/// A raw TCP connection to the daemon from `source` (any 127.0.0.0/8 address: another client),
/// for what no well-behaved client sends.
inline int connectFrom(int port, const char* source = "127.0.0.1") {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in from{};
  from.sin_family = AF_INET;
  ::inet_pton(AF_INET, source, &from.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof from) != 0) throw std::runtime_error("bind");
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof to) != 0) throw std::runtime_error("connect");
  return fd;
}

inline nlohmann::json body(const httplib::Result& r) {
  if (!r) throw std::runtime_error("no answer: " + httplib::to_string(r.error()));
  return nlohmann::json::parse(r->body);
}

}  // namespace poreflow::testing
