#include "orchestrator/api/HttpServer.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <thread>
#include <tuple>
#include <utility>

#include "engine/core/Error.hpp"
#include "orchestrator/api/RequestHead.hpp"

namespace poreflow::api {

namespace {

using SteadyClock = std::chrono::steady_clock;

int millisUntil(SteadyClock::time_point deadline) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - SteadyClock::now()).count();
  return static_cast<int>(std::clamp<long long>(ms, 0, 1'000'000));
}

SteadyClock::time_point after(double seconds) {
  return SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(seconds));
}

const char* reason(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 408:
      return "Request Timeout";
    case 413:
      return "Content Too Large";
    case 415:
      return "Unsupported Media Type";
    case 417:
      return "Expectation Failed";
    case 431:
      return "Request Header Fields Too Large";
    case 501:
      return "Not Implemented";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return "Error";
  }
}

std::string refusalResponse(const Refusal& r) {
  const std::string body = nlohmann::json{{"error", r.message}, {"field", r.field}}.dump(
      -1, ' ', false, nlohmann::json::error_handler_t::replace);
  return "HTTP/1.1 " + std::to_string(r.status) + " " + reason(r.status) +
         "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nConnection: close\r\n" + (r.status == 503 ? "Retry-After: 1\r\n" : "") + "\r\n" + body;
}

bool isLoopbackName(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr a{};
  return ::inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

bool isIpLiteral(const std::string& host) {
  in_addr a4{};
  in6_addr a6{};
  return ::inet_pton(AF_INET, host.c_str(), &a4) == 1 || ::inet_pton(AF_INET6, host.c_str(), &a6) == 1;
}

/// Host's name and port ("[::1]:8080" -> "::1", "8080").
std::pair<std::string, std::string> splitHost(const std::string& value) {
  if (!value.empty() && value[0] == '[') {
    const auto close = value.find(']');
    if (close == std::string::npos) return {value, ""};
    return {value.substr(1, close - 1),
            close + 1 < value.size() && value[close + 1] == ':' ? value.substr(close + 2) : ""};
  }
  const auto colon = value.find(':');
  if (colon == std::string::npos || value.find(':', colon + 1) != std::string::npos) return {value, ""};
  return {value.substr(0, colon), value.substr(colon + 1)};
}

/// An IPv4 or IPv6 socket address as text and port.
std::pair<std::string, int> addressOf(const sockaddr_storage& addr) {
  char text[INET6_ADDRSTRLEN] = "";
  if (addr.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<const sockaddr_in6*>(&addr);
    ::inet_ntop(AF_INET6, &a->sin6_addr, text, sizeof text);
    return {text, ntohs(a->sin6_port)};
  }
  const auto* a = reinterpret_cast<const sockaddr_in*>(&addr);
  ::inet_ntop(AF_INET, &a->sin_addr, text, sizeof text);
  return {text, ntohs(a->sin_port)};
}

}  // namespace

// ---- the policy on a request head, before its body is read ------------------------------------

namespace {

struct Listening {
  std::string host;
  int port = 0;
};

/// DNS rebinding: a page whose name an attacker points at this address sends its own Host.
std::optional<Refusal> checkHost(const RequestHead& h, const HttpLimits& limits, const Listening& at) {
  const auto value = h.header("Host");
  if (!value) return std::nullopt;  // HTTP/1.0 without Host: no name to check
  const std::string full = asciiLower(*value);
  const auto [name, port] = splitHost(full);
  for (const auto& allowed : limits.allowed_hosts)
    if (asciiLower(allowed) == full || asciiLower(allowed) == name) return std::nullopt;
  const bool wildcard = at.host.empty() || at.host == "0.0.0.0" || at.host == "::";
  const bool port_ok = port.empty() || port == std::to_string(at.port);
  const bool name_ok = name == asciiLower(at.host) || (isLoopbackName(name) && (wildcard || isLoopbackName(at.host))) ||
                       (wildcard && isIpLiteral(name));
  if (port_ok && name_ok) return std::nullopt;
  return Refusal{403,
                 "Host: " + *value +
                     " is not this server's address (a foreign name is how DNS rebinding reaches a "
                     "local service); start poreflowd with --allow-host NAME to serve it",
                 "Host"};
}

/// Cross-site requests: a browser names the page's origin on every cross-origin mutation.
std::optional<Refusal> checkOrigin(const RequestHead& h, const HttpLimits& limits) {
  if (!h.isMutation()) return std::nullopt;
  const auto origin = h.header("Origin");
  if (origin &&
      std::find(limits.allowed_origins.begin(), limits.allowed_origins.end(), *origin) != limits.allowed_origins.end())
    return std::nullopt;
  const auto host = h.header("Host");
  if (origin && (!host || asciiLower(*origin) != "http://" + asciiLower(*host)))
    return Refusal{403,
                   "Origin: " + *origin +
                       " may not change this server's state (a cross-site request); start poreflowd "
                       "with --allow-origin ORIGIN to let that page do so",
                   "Origin"};
  const auto site = h.header("Sec-Fetch-Site");
  if (!origin && site && asciiLower(*site) != "same-origin" && asciiLower(*site) != "none")
    return Refusal{403, "Sec-Fetch-Site: " + *site + ": a cross-site request may not change this server's state",
                   "Sec-Fetch-Site"};
  return std::nullopt;
}

std::optional<Refusal> checkPolicy(const RequestHead& h, const HttpLimits& limits, const Listening& at) {
  if (auto r = checkHost(h, limits, at)) return r;
  if (auto r = checkOrigin(h, limits)) return r;
  if (h.isMutation() && !limits.token.empty() &&
      !constantTimeEqual(h.header("Authorization").value_or(""), "Bearer " + limits.token))
    return Refusal{401, "this request needs the header Authorization: Bearer <token>", "Authorization"};
  if (h.chunked || h.content_length.value_or(0) > 0) {
    const std::string type = asciiLower(h.header("Content-Type").value_or(""));
    const auto semi = type.find(';');
    std::string media = type.substr(0, semi);
    media.erase(std::remove(media.begin(), media.end(), ' '), media.end());
    const std::string params = semi == std::string::npos ? "" : type.substr(semi);
    if (media != "application/json" ||
        (params.find("charset") != std::string::npos && params.find("utf-8") == std::string::npos))
      return Refusal{415,
                     "Content-Type: a body must be application/json in UTF-8 (got \"" +
                         h.header("Content-Type").value_or("") + "\")",
                     "Content-Type"};
  }
  return std::nullopt;
}

}  // namespace

// ---- one connection: the socket side, and the in-memory stream httplib reads -----------------

class HttpServer::Connection final : public httplib::Stream {
 public:
  Connection(int fd, std::string ip, int port, const HttpLimits& limits)
      : m_fd(fd), m_ip(std::move(ip)), m_port(port), m_limits(limits) {}

  enum class Got { Request, Closed, Refused };

  /// Reads the next request whole (waiting at most first_wait_s for its first byte) or says why not.
  Got readRequest(double first_wait_s, const Listening& at, std::string& normalized, Refusal& refusal) {
    const auto first = after(first_wait_s);
    while (m_pending.empty())
      if (receive(first) != Recv::Data) return Got::Closed;
    const auto deadline = after(m_limits.request_timeout_s);
    while (m_pending.starts_with("\r\n")) m_pending.erase(0, 2);
    std::size_t end = 0;
    while ((end = m_pending.find("\r\n\r\n")) == std::string::npos) {
      if (m_pending.size() > m_limits.max_head_bytes) return refuse(refusal, headTooLarge());
      const Recv got = receive(deadline);
      if (got == Recv::Closed) return Got::Closed;
      if (got == Recv::Timeout) return refuse(refusal, timedOut());
      while (m_pending.starts_with("\r\n")) m_pending.erase(0, 2);
    }
    if (end > m_limits.max_head_bytes) return refuse(refusal, headTooLarge());
    const std::string head_text = m_pending.substr(0, end);
    m_pending.erase(0, end + 4);
    const auto head = parseRequestHead(head_text, m_limits.max_body_bytes, refusal);
    if (!head) return Got::Refused;
    if (auto r = checkTarget(head->target)) return refuse(refusal, *r);
    if (auto r = checkPolicy(*head, m_limits, at)) return refuse(refusal, *r);
    m_wants_close = head->wants_close;
    if (head->expect_continue && !sendAll("HTTP/1.1 100 Continue\r\n\r\n")) return Got::Closed;
    std::string body;
    if (const Got got = readBody(*head, deadline, body, refusal); got != Got::Request) return got;
    normalized = head->normalized(body.size()) + body;
    return Got::Request;
  }

  void setRequest(std::string bytes) {
    m_request = std::move(bytes);
    m_pos = 0;
  }
  bool wantsClose() const { return m_wants_close; }

  /// Sends a refusal, then closes gently (the client may still be sending what was refused).
  void refuseAndClose(const Refusal& r) {
    sendAll(refusalResponse(r));
    ::shutdown(m_fd, SHUT_WR);
    const auto until = after(1.0);
    char sink[4096];
    for (std::size_t drained = 0; drained < (1u << 20);) {
      pollfd p{m_fd, POLLIN, 0};
      if (::poll(&p, 1, millisUntil(until)) <= 0) break;
      const ssize_t n = ::recv(m_fd, sink, sizeof sink, 0);
      if (n <= 0) break;
      drained += static_cast<std::size_t>(n);
    }
  }

  bool sendAll(const std::string& s) { return write(s.data(), s.size()) == static_cast<ssize_t>(s.size()); }

  // httplib::Stream: the request comes from memory, the response goes to the socket.
  bool is_readable() const override { return m_pos < m_request.size(); }
  bool is_writable() const override {
    pollfd p{m_fd, POLLOUT, 0};
    return ::poll(&p, 1, static_cast<int>(m_limits.write_timeout_s * 1000)) > 0 && !(p.revents & (POLLERR | POLLHUP));
  }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, m_request.size() - m_pos);
    std::memcpy(ptr, m_request.data() + m_pos, n);
    m_pos += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    const auto deadline = after(m_limits.write_timeout_s);
    std::size_t sent = 0;
    while (sent < size) {
      pollfd p{m_fd, POLLOUT, 0};
      if (::poll(&p, 1, millisUntil(deadline)) <= 0 || (p.revents & (POLLERR | POLLHUP))) return -1;
      const ssize_t n = ::send(m_fd, ptr + sent, size - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) return -1;
      sent += static_cast<std::size_t>(n);
    }
    return static_cast<ssize_t>(sent);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = m_ip;
    port = m_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    ip.clear();
    port = 0;
    if (::getsockname(m_fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) std::tie(ip, port) = addressOf(addr);
  }
  socket_t socket() const override { return m_fd; }

 private:
  enum class Recv { Data, Closed, Timeout };

  Recv receive(SteadyClock::time_point deadline) {
    char buf[16384];
    while (true) {
      pollfd p{m_fd, POLLIN, 0};
      const int ready = ::poll(&p, 1, millisUntil(deadline));
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) return Recv::Timeout;
      if (ready < 0) return Recv::Closed;
      const ssize_t n = ::recv(m_fd, buf, sizeof buf, MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) return Recv::Closed;
      m_pending.append(buf, static_cast<std::size_t>(n));
      return Recv::Data;
    }
  }

  Got readBody(const RequestHead& head, SteadyClock::time_point deadline, std::string& body, Refusal& refusal) {
    if (head.chunked) {
      ChunkedDecoder chunks(m_limits.max_body_bytes);
      while (!chunks.feed(m_pending, body, refusal)) {
        if (refusal.status) return refuse(refusal, refusal);
        const Recv got = receive(deadline);
        if (got == Recv::Closed) return Got::Closed;
        if (got == Recv::Timeout) return refuse(refusal, timedOut());
      }
      return Got::Request;
    }
    const std::size_t n = head.content_length.value_or(0);
    while (m_pending.size() < n) {
      const Recv got = receive(deadline);
      if (got == Recv::Closed) return Got::Closed;
      if (got == Recv::Timeout) return refuse(refusal, timedOut());
    }
    body = m_pending.substr(0, n);
    m_pending.erase(0, n);
    return Got::Request;
  }

  Refusal headTooLarge() const {
    return {431, "the request's head is larger than " + std::to_string(m_limits.max_head_bytes) + " bytes", ""};
  }
  Refusal timedOut() const {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%g", m_limits.request_timeout_s);
    return {408, std::string("the request did not arrive whole within ") + seconds + " s", ""};
  }
  static Got refuse(Refusal& out, const Refusal& r) {
    out = r;
    return Got::Refused;
  }

  int m_fd;
  std::string m_ip;
  int m_port;
  const HttpLimits& m_limits;
  std::string m_pending;  ///< bytes read from the socket and not yet used (a pipelined request)
  std::string m_request;  ///< the normalized request httplib is reading
  std::size_t m_pos = 0;
  bool m_wants_close = false;
};

// ---- stream slots ---------------------------------------------------------------------------

std::shared_ptr<void> StreamSlots::acquire(const std::string& client) {
  std::lock_guard lock(m_mutex);
  if (m_total >= m_max_total || m_per_client[client] >= m_max_per_client) return nullptr;
  ++m_total;
  ++m_per_client[client];
  return std::shared_ptr<void>(this, [this, client](void*) {
    std::lock_guard release(m_mutex);
    --m_total;
    if (--m_per_client[client] == 0) m_per_client.erase(client);
  });
}

int StreamSlots::open() const {
  std::lock_guard lock(m_mutex);
  return m_total;
}

// ---- the server -----------------------------------------------------------------------------

HttpServer::HttpServer(HttpLimits limits)
    : m_limits(std::move(limits)), m_streams(m_limits.max_streams, m_limits.max_streams_per_client) {
  if (::pipe2(m_wake, O_CLOEXEC) != 0) throw engine::IoError(std::string("pipe: ") + std::strerror(errno));
}

HttpServer::~HttpServer() {
  stopServing();
  for (const int fd : m_wake)
    if (fd >= 0) ::close(fd);
}

int HttpServer::bindListener(const std::string& host, int port) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found); rc != 0)
    throw engine::InputError("cannot listen on " + where + ": " + ::gai_strerror(rc));
  std::unique_ptr<addrinfo, void (*)(addrinfo*)> addresses(found, ::freeaddrinfo);
  const int fd = ::socket(found->ai_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw engine::InputError("cannot listen on " + where + ": " + std::strerror(errno));
  const int yes = 1;
  // SO_REUSEADDR only lets a restart bind past TIME_WAIT; unlike SO_REUSEPORT (httplib's
  // default) it never lets two listeners share the port.
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  if (::bind(fd, found->ai_addr, found->ai_addrlen) != 0 || ::listen(fd, 512) != 0) {
    const int err = errno;
    ::close(fd);
    throw engine::InputError("cannot listen on " + where + ": " +
                             (err == EADDRINUSE ? std::string("the address is already in use (another poreflowd?)")
                                                : std::string(std::strerror(err))));
  }
  sockaddr_storage bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  m_port = addressOf(bound).second;
  m_host = host;
  m_listen_fd = fd;
  // httplib's content providers (the event streams) run while its listening socket is valid.
  svr_sock_ = fd;
  return m_port;
}

bool HttpServer::admit(const std::string& client) {
  std::lock_guard lock(m_mutex);
  if (m_stopping || static_cast<int>(m_fds.size()) >= m_limits.max_connections) return false;
  if (m_per_client[client] >= m_limits.max_connections_per_client) return false;
  ++m_per_client[client];
  return true;
}

void HttpServer::release(const std::string& client, int fd) {
  ::close(fd);
  std::lock_guard lock(m_mutex);
  m_fds.erase(fd);
  if (--m_per_client[client] <= 0) m_per_client.erase(client);
  m_drained.notify_all();
}

int HttpServer::openConnections() const {
  std::lock_guard lock(m_mutex);
  return static_cast<int>(m_fds.size());
}

void HttpServer::serveConnections() {
  while (!m_stopping) {
    pollfd p[2] = {{m_listen_fd, POLLIN, 0}, {m_wake[0], POLLIN, 0}};
    if (::poll(p, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (m_stopping || p[1].revents) break;
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    const int fd = ::accept4(m_listen_fd, reinterpret_cast<sockaddr*>(&addr), &len, SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EMFILE || errno == ENFILE) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    const auto [client, port] = addressOf(addr);
    const int yes = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);  // else delayed ACKs slow each answer
    if (!admit(client)) {
      // Refused at once, without a thread: the answer fits the socket's send buffer.
      const std::string busy =
          refusalResponse({503,
                           "too many connections (" + std::to_string(m_limits.max_connections) + " in all, " +
                               std::to_string(m_limits.max_connections_per_client) + " per client): try again shortly",
                           ""});
      [[maybe_unused]] const auto n = ::send(fd, busy.data(), busy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      ::close(fd);
      if (m_on_refused) m_on_refused(503);
      continue;
    }
    {
      std::lock_guard lock(m_mutex);
      m_fds.insert(fd);
    }
    std::thread([this, fd, client, port] {
      try {
        serveConnection(fd, client, port);
      } catch (...) {  // nothing a client sends ends the process
      }
      release(client, fd);
    }).detach();
  }
}

void HttpServer::serveConnection(int fd, const std::string& client, int client_port) {
  Connection connection(fd, client, client_port, m_limits);
  const Listening at{m_host, m_port};
  for (int n = 0; n < m_limits.max_requests_per_connection && !m_stopping; ++n) {
    std::string request;
    Refusal refusal;
    const double wait_s = n == 0 ? m_limits.request_timeout_s : m_limits.idle_timeout_s;
    const auto got = connection.readRequest(wait_s, at, request, refusal);
    if (got == Connection::Got::Closed) return;
    if (got == Connection::Got::Refused) {
      if (m_on_refused) m_on_refused(refusal.status);
      return connection.refuseAndClose(refusal);
    }
    connection.setRequest(std::move(request));
    const bool close = connection.wantsClose() || n + 1 == m_limits.max_requests_per_connection;
    bool closed = false;
    if (!process_request(connection, close, closed, nullptr) || close || closed) return;
  }
}

void HttpServer::stopServing() {
  if (m_stopping.exchange(true)) return;
  svr_sock_ = INVALID_SOCKET;  // ends httplib's content providers at their next turn
  if (m_wake[1] >= 0) [[maybe_unused]]
    const auto n = ::write(m_wake[1], "x", 1);
  std::unique_lock lock(m_mutex);
  for (const int fd : m_fds) ::shutdown(fd, SHUT_RDWR);
  m_drained.wait_for(lock, std::chrono::seconds(20), [this] { return m_fds.empty(); });
  if (m_listen_fd >= 0) ::close(m_listen_fd);
  m_listen_fd = -1;
}

}  // namespace poreflow::api
