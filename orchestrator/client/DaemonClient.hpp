#pragma once
/// @file DaemonClient.hpp
/// The CLI's side of /api/v1: JSON requests to a poreflowd by URL, its errors as exceptions
/// that carry the daemon's message and field.
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace httplib {
class Client;
}

namespace poreflow::client {

/// The daemon refused (4xx/5xx: its {"error", "field"}), or could not be reached.
class DaemonError : public std::runtime_error {
 public:
  DaemonError(int status, const std::string& message) : std::runtime_error(message), m_status(status) {}
  int status() const { return m_status; }  ///< 0: no answer

 private:
  int m_status;
};

class DaemonClient {
 public:
  /// url: http://HOST:PORT (a trailing / or /api/v1 is allowed); token: "" for none.
  DaemonClient(const std::string& url, std::string token);
  ~DaemonClient();
  nlohmann::json get(const std::string& path);  ///< path under /api/v1
  nlohmann::json post(const std::string& path, const nlohmann::json& body);

 private:
  nlohmann::json answer(const std::string& what, int status, const std::string& body);
  std::unique_ptr<httplib::Client> m_client;
  std::string m_url, m_token;
};

}  // namespace poreflow::client
