#pragma once
/// @file WebAssets.hpp
/// The page of web/, compiled into the daemon by EmbedWeb.cmake: poreflowd serves it at / with
/// nothing fetched from anywhere else at run time.
#include <string_view>
#include <vector>

namespace poreflow::api {

struct WebAsset {
  std::string_view path;          ///< "/index.html", "/app.js", ...
  std::string_view content_type;  ///< as served
  std::string_view bytes;
};

/// Every file of the page, sorted by path.
const std::vector<WebAsset>& webAssets();

}  // namespace poreflow::api
