// The dashboard's files (web/), compiled into the binary by cmake/GwrlEmbed.cmake, and a
// lookup that serves them either from those bytes or, for development, from a directory.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>

namespace gwrl::server {

struct WebAsset {
  const char* path;  // relative to web/, e.g. "js/app.js"
  const unsigned char* data;
  size_t size;
  const char* mime;
};

// Defined in the generated <target>_web_assets.cpp.
std::span<const WebAsset> web_assets();

struct StaticFile {
  std::string body;
  std::string mime;
};

// MIME type for a file name, from its extension.
std::string mime_for_path(const std::string& path);

// Resolves a request path ("/", "/js/app.js") to a file: from `web_root` when it is not
// empty, else from the embedded assets. "/" means index.html. Paths with "..", a
// backslash or a NUL byte are refused (nullopt), so nothing outside the root is served.
std::optional<StaticFile> find_static_file(const std::string& request_path,
                                           const std::string& web_root);

}  // namespace gwrl::server
