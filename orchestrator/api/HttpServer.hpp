#pragma once
/// @file HttpServer.hpp
/// The daemon's HTTP server: its own listener and connections in front of cpp-httplib's
/// routing. cpp-httplib 0.11 (Debian 12) takes a thread from a fixed pool per connection for as
/// long as the client holds it, reads headers without a deadline, lets chunked bodies past its
/// size limit and binds with SO_REUSEPORT; a network-facing daemon needs none of that. Here:
/// - connections are bounded in all and per client address, refused with a 503 at once;
/// - a request's head and body must arrive within a deadline, an idle keep-alive ends;
/// - the head is read and checked before any body byte (framing, size, Host, Origin, token,
///   Content-Type: see docs/service.md, "Limits"), the body read whole (chunked decoded, at
///   most max_body_bytes), and only then is the normalized request handed to httplib's
///   process_request over an in-memory stream that writes to the socket with a deadline;
/// - event streams take a slot of their own bounded pool (StreamSlots), so held streams never
///   take the connections that /healthz and the page need.
#include <httplib.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace poreflow::api {

struct HttpLimits {
  int max_connections = 256;
  int max_connections_per_client = 32;
  int max_streams = 64;  ///< event streams in all
  int max_streams_per_client = 8;
  double idle_timeout_s = 5.0;      ///< a kept-alive connection with no new request closes
  double request_timeout_s = 10.0;  ///< from a request's first byte to its last
  double write_timeout_s = 10.0;    ///< a client that reads nothing this long is dropped
  std::size_t max_head_bytes = 16 * 1024;
  std::size_t max_body_bytes = 1 << 20;
  int max_requests_per_connection = 1000;
  std::vector<std::string> allowed_hosts;    ///< Host names served besides the listening address
  std::vector<std::string> allowed_origins;  ///< origins (scheme://host[:port]) that may mutate
  std::string token;                         ///< empty: none needed
};

/// Slots for long-lived event streams, in all and per client.
class StreamSlots {
 public:
  StreamSlots(int max_total, int max_per_client) : m_max_total(max_total), m_max_per_client(max_per_client) {}
  /// A slot held for as long as the returned handle lives; null when the limit is reached.
  std::shared_ptr<void> acquire(const std::string& client);
  int open() const;

 private:
  mutable std::mutex m_mutex;
  std::map<std::string, int> m_per_client;
  int m_total = 0;
  int m_max_total, m_max_per_client;
};

class HttpServer : public httplib::Server {
 public:
  explicit HttpServer(HttpLimits limits);
  ~HttpServer() override;

  /// Binds and listens on host:port (port 0: a free one) without SO_REUSEPORT, so that a second
  /// daemon on a port in use is refused; returns the port. Throws engine::InputError naming
  /// the address and the reason.
  int bindListener(const std::string& host, int port);
  /// Accepts and serves connections until stopServing(); call from one thread.
  void serveConnections();
  /// Stops accepting, ends every connection and waits (at most a few seconds) for them.
  void stopServing();

  StreamSlots& streams() { return m_streams; }
  int openConnections() const;
  /// Told the status of each request refused before routing (for /metrics); set before serving.
  void onRefused(std::function<void(int status)> count) { m_on_refused = std::move(count); }

 private:
  class Connection;
  bool admit(const std::string& client);
  void release(const std::string& client, int fd);
  void serveConnection(int fd, const std::string& client, int client_port);

  HttpLimits m_limits;
  StreamSlots m_streams;
  std::function<void(int)> m_on_refused;
  int m_listen_fd = -1;
  int m_wake[2] = {-1, -1};
  std::string m_host;
  int m_port = 0;
  std::atomic<bool> m_stopping{false};
  mutable std::mutex m_mutex;
  std::condition_variable m_drained;
  std::map<std::string, int> m_per_client;
  std::set<int> m_fds;  ///< open connections, shut down by stopServing()
};

}  // namespace poreflow::api
