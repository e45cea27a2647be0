#include "orchestrator/client/DaemonClient.hpp"

#include <httplib.h>

namespace poreflow::client {

using json = nlohmann::json;

DaemonClient::DaemonClient(const std::string& url, std::string token) : m_token(std::move(token)) {
  m_url = url;
  for (const std::string suffix : {"/", "/api/v1", "/"})
    if (m_url.size() > suffix.size() && m_url.ends_with(suffix)) m_url.resize(m_url.size() - suffix.size());
  if (!m_url.starts_with("http://"))
    throw DaemonError(0, "the daemon's URL must start with http:// (got '" + url + "')");
  m_client = std::make_unique<httplib::Client>(m_url);
  if (!m_client->is_valid()) throw DaemonError(0, "not a URL: '" + url + "'");
  m_client->set_connection_timeout(5, 0);
  m_client->set_read_timeout(60, 0);
}

DaemonClient::~DaemonClient() = default;

json DaemonClient::answer(const std::string& what, int status, const std::string& body) {
  json j = json::parse(body, nullptr, false);
  if (status >= 200 && status < 300) {
    if (j.is_discarded()) throw DaemonError(status, what + ": the daemon's answer is not JSON");
    return j;
  }
  std::string message = what + ": HTTP " + std::to_string(status);
  if (j.is_object() && j.contains("error")) message = j["error"].get<std::string>();
  throw DaemonError(status, message);
}

json DaemonClient::get(const std::string& path) {
  const auto r = m_client->Get("/api/v1" + path);
  if (!r)
    throw DaemonError(0, "no answer from " + m_url + " (" + httplib::to_string(r.error()) + "): is poreflowd running?");
  return answer("GET " + path, r->status, r->body);
}

json DaemonClient::post(const std::string& path, const json& body) {
  httplib::Headers headers;
  if (!m_token.empty()) headers.emplace("Authorization", "Bearer " + m_token);
  const auto r = m_client->Post("/api/v1" + path, headers, body.dump(), "application/json");
  if (!r)
    throw DaemonError(0, "no answer from " + m_url + " (" + httplib::to_string(r.error()) + "): is poreflowd running?");
  return answer("POST " + path, r->status, r->body);
}

}  // namespace poreflow::client
