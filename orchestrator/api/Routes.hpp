#pragma once
/// @file Routes.hpp
/// Every route of /api/v1, wired in one place (schema/openapi.yaml describes them). A handler
/// parses its request, calls the queue (writes) or a StudyReader (reads) and serialises; every
/// error is JSON {"error", "field"} with its status, and nothing is half-stored.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace httplib {
class Server;
}

namespace poreflow::queue {
class JobQueue;
}
namespace poreflow::workers {
class WorkerPool;
}
namespace poreflow::diagram {
class PhaseDiagram;
}

namespace poreflow::api {

inline constexpr std::size_t kMaxBodyBytes = 1 << 20;

class Metrics;
class StreamSlots;
class EngineSpeed;

/// A route as the API describes it: "GET", "/api/v1/jobs/{id}".
struct RouteInfo {
  std::string method, path;
};

struct Services {
  queue::JobQueue* queue = nullptr;
  workers::WorkerPool* pool = nullptr;  ///< woken on submit and retry; may be null
  diagram::PhaseDiagram* diagram = nullptr;
  Metrics* metrics = nullptr;      ///< request counts and latencies; may be null
  StreamSlots* streams = nullptr;  ///< bounds the event streams; null: unbounded
  EngineSpeed* speed = nullptr;    ///< prices the dry run; null: no price
  std::filesystem::path data_dir;
  std::string database_path;  ///< readers open it read-only, one connection per thread
  std::string token;          ///< empty: no token needed
  int workers = 0, threads_per_job = 0;
};

void registerRoutes(httplib::Server& server, const Services& services);
/// The same; returns the routes registered, in order.
std::vector<RouteInfo> registerRoutesWithTable(httplib::Server& server, const Services& services);
/// Every route the daemon serves (`poreflowd --routes`; checked against schema/openapi.yaml).
std::vector<RouteInfo> describeRoutes();

/// The page of web/ at / (WebRoutes.cpp); registerRoutes calls it. Returns each path and
/// its pattern.
std::vector<std::pair<std::string, std::string>> registerWebRoutes(httplib::Server& server);

/// Ends every open event stream (call before Server::stop()).
void closeEventStreams(const Services& services);

}  // namespace poreflow::api
