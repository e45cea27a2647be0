#include <httplib.h>

#include <string>
#include <utility>
#include <vector>

#include "orchestrator/api/Routes.hpp"
#include "orchestrator/api/WebAssets.hpp"

namespace poreflow::api {

namespace {
/// The page loads only its own files: no CDN, no inline script, nothing from elsewhere.
constexpr const char* kContentSecurityPolicy =
    "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; script-src 'self'; "
    "connect-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'";

void serve(const WebAsset& asset, httplib::Response& res) {
  res.status = 200;
  res.set_header("Content-Security-Policy", kContentSecurityPolicy);
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Cache-Control", "no-cache");  // a new daemon's page is picked up at once
  res.set_content(std::string(asset.bytes), std::string(asset.content_type));
}
}  // namespace

std::vector<std::pair<std::string, std::string>> registerWebRoutes(httplib::Server& server) {
  std::vector<std::pair<std::string, std::string>> routes;
  for (const WebAsset& asset : webAssets()) {
    const auto handler = [&asset](const httplib::Request&, httplib::Response& res) { serve(asset, res); };
    std::string pattern;  // httplib matches a regular expression: the dots are literal
    for (const char c : asset.path) pattern += c == '.' ? std::string("\\.") : std::string(1, c);
    server.Get(pattern, handler);
    routes.emplace_back(std::string(asset.path), pattern);
    if (asset.path == "/index.html") {
      server.Get("/", handler);
      routes.emplace_back("/", "/");
    }
  }
  return routes;
}

}  // namespace poreflow::api
