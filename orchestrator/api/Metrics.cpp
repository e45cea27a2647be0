#include "orchestrator/api/Metrics.hpp"

#include <cctype>
#include <cstdio>
#include <sstream>

namespace poreflow::api {

void Metrics::record(const std::string& method_sent, const std::string& route, int status, double seconds) {
  static const char* const kMethods[] = {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"};
  std::string method = "other";
  for (const char* m : kMethods)
    if (method_sent == m) method = m;
  std::lock_guard lock(m_mutex);
  ++m_requests[{method, route, status}];
  Histogram& h = m_latency[route];
  for (std::size_t b = 0; b < kBuckets.size(); ++b)
    if (seconds <= kBuckets[b]) ++h.buckets[b];
  ++h.count;
  h.sum += seconds;
}

void Metrics::refused(int status) {
  std::lock_guard lock(m_mutex);
  ++m_refused[status];
}

std::string Metrics::text() const {
  std::lock_guard lock(m_mutex);
  std::ostringstream out;
  out << "# HELP poreflow_http_refused_total Requests the HTTP front refused before routing, by status.\n"
      << "# TYPE poreflow_http_refused_total counter\n";
  for (const auto& [status, n] : m_refused)
    out << "poreflow_http_refused_total{status=\"" << status << "\"} " << n << "\n";
  out << "# HELP poreflow_http_requests_total HTTP requests by method, route and status.\n"
      << "# TYPE poreflow_http_requests_total counter\n";
  for (const auto& [key, n] : m_requests)
    out << "poreflow_http_requests_total{method=\"" << std::get<0>(key) << "\",route=\"" << std::get<1>(key)
        << "\",status=\"" << std::get<2>(key) << "\"} " << n << "\n";
  out << "# HELP poreflow_http_request_duration_seconds Time to answer a request, by route.\n"
      << "# TYPE poreflow_http_request_duration_seconds histogram\n";
  for (const auto& [route, h] : m_latency) {
    for (std::size_t b = 0; b < kBuckets.size(); ++b) {
      char le[32];
      std::snprintf(le, sizeof le, "%g", kBuckets[b]);
      out << "poreflow_http_request_duration_seconds_bucket{route=\"" << route << "\",le=\"" << le << "\"} "
          << h.buckets[b] << "\n";
    }
    out << "poreflow_http_request_duration_seconds_bucket{route=\"" << route << "\",le=\"+Inf\"} " << h.count << "\n"
        << "poreflow_http_request_duration_seconds_sum{route=\"" << route << "\"} " << h.sum << "\n"
        << "poreflow_http_request_duration_seconds_count{route=\"" << route << "\"} " << h.count << "\n";
  }
  return out.str();
}

}  // namespace poreflow::api
