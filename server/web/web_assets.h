#pragma once

// The web view's page (server/web/assets/*: HTML, CSS, plain JavaScript written here, no
// third-party code), embedded into the binary at build time by embed_assets.cmake, so that
// pto-server needs no files beside it to serve it.

#include <string_view>

namespace pto::server {

/// One embedded file, served at "/assets/<name>".
struct WebAsset {
  std::string_view name;          ///< file name, e.g. "job.js"
  std::string_view content_type;  ///< e.g. "text/javascript; charset=utf-8"
  std::string_view body;
};

/// The asset of that name, or nullptr. Thread safe (the assets are constants).
[[nodiscard]] const WebAsset* findWebAsset(std::string_view name);

}  // namespace pto::server
