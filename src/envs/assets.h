// The data files of assets/ (the Factory scene, ...), compiled into the binary by
// cmake/GwrlEmbed.cmake so that it needs no files next to it.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>

namespace gwrl::envs {

struct EmbeddedAsset {
  const char* path;  // relative to assets/, e.g. "factory/scene.json"
  const unsigned char* data;
  size_t size;
  const char* mime;
};

// Defined in the generated <target>_embedded_assets.cpp.
std::span<const EmbeddedAsset> embedded_assets();

// The bytes of one embedded file; throws std::out_of_range naming a path that is not there.
std::string_view embedded_asset(std::string_view path);

}  // namespace gwrl::envs
