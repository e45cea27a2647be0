#pragma once
/// @file Metrics.hpp
/// Request counts and latency histograms per route, for GET /api/v1/metrics (Prometheus text
/// format, with the job gauges the routes add).
#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

namespace poreflow::api {

class Metrics {
 public:
  /// Upper bounds of the latency buckets [s].
  static constexpr std::array<double, 10> kBuckets = {0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.5, 2.0};

  /// One request: `route` is the route's own pattern ("/api/v1/jobs/{id}", or "other"), never
  /// the client's path; a method outside HTTP's usual few counts as "other".
  void record(const std::string& method, const std::string& route, int status, double seconds);
  /// One request the HTTP front refused before any route saw it (HttpServer: 503 at the
  /// connection limit, 408, 413, 431, 403, ...), by its status.
  void refused(int status);
  /// The counters and histograms as Prometheus text.
  std::string text() const;

 private:
  struct Histogram {
    std::array<std::uint64_t, kBuckets.size()> buckets{};
    std::uint64_t count = 0;
    double sum = 0;
  };
  mutable std::mutex m_mutex;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> m_requests;  ///< method, route, status
  std::map<std::string, Histogram> m_latency;                                     ///< by route
  std::map<int, std::uint64_t> m_refused;                                         ///< by status
};

}  // namespace poreflow::api
