// Serving the dashboard's files: embedded bytes by default, a directory on disk with
// `gwrl serve --web-root` (edit the page and reload without rebuilding).
#include "server/web_assets.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace gwrl::server {

std::string mime_for_path(const std::string& path) {
  static const std::map<std::string, std::string> types = {
      {"html", "text/html; charset=utf-8"},
      {"js", "text/javascript; charset=utf-8"},
      {"mjs", "text/javascript; charset=utf-8"},
      {"css", "text/css; charset=utf-8"},
      {"json", "application/json"},
      {"svg", "image/svg+xml"},
      {"png", "image/png"},
      {"ico", "image/x-icon"},
      {"txt", "text/plain; charset=utf-8"},
      {"md", "text/markdown; charset=utf-8"},
      {"csv", "text/csv; charset=utf-8"}};
  const auto dot = path.rfind('.');
  if (dot == std::string::npos) return "application/octet-stream";
  std::string ext = path.substr(dot + 1);
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  const auto it = types.find(ext);
  return it == types.end() ? "application/octet-stream" : it->second;
}

namespace {

bool safe_relative_path(const std::string& rel) {
  if (rel.empty() || rel.front() == '/') return false;
  if (rel.find('\\') != std::string::npos || rel.find('\0') != std::string::npos) return false;
  std::stringstream parts(rel);
  std::string part;
  while (std::getline(parts, part, '/'))
    if (part.empty() || part == "." || part == "..") return false;
  return true;
}

}  // namespace

std::optional<StaticFile> find_static_file(const std::string& request_path,
                                           const std::string& web_root) {
  std::string rel = request_path;
  while (!rel.empty() && rel.front() == '/') rel.erase(rel.begin());
  if (rel.empty()) rel = "index.html";
  if (!safe_relative_path(rel)) return std::nullopt;
  if (!web_root.empty()) {
    const std::string path = web_root + "/" + rel;
    if (!std::filesystem::is_regular_file(path)) return std::nullopt;
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::nullopt;
    std::ostringstream body;
    body << in.rdbuf();
    return StaticFile{body.str(), mime_for_path(rel)};
  }
  for (const auto& asset : web_assets())
    if (rel == asset.path)
      return StaticFile{std::string(reinterpret_cast<const char*>(asset.data), asset.size),
                        asset.mime};
  return std::nullopt;
}

}  // namespace gwrl::server
