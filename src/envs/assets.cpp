// Lookup of the files embedded from assets/ (assets.h).
#include "envs/assets.h"

#include <stdexcept>
#include <string>

namespace gwrl::envs {

std::string_view embedded_asset(std::string_view path) {
  for (const EmbeddedAsset& a : embedded_assets())
    if (path == a.path) return {reinterpret_cast<const char*>(a.data), a.size};
  throw std::out_of_range("no embedded asset '" + std::string(path) + "' (files of assets/ are " +
                          "compiled in at build time)");
}

}  // namespace gwrl::envs
