// Reading the Factory scene file (assets/factory/scene.json, docs/factory.md): a cursor over
// its objects whose values are checked as they are taken, by the settings' validator
// (util/settings.h), with errors that name the field by its JSON path
// ("materials.north_wall.windows.z[1]: must be in [0, 3] (got 5)"), so a mistake in a
// hand-edited scene is found at once.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "envs/raster_renderer.h"

namespace gwrl::envs::factory {

// One object of the scene file. Every getter throws std::invalid_argument("factory scene:
// <path>: <what>") for a missing or ill-typed field; finish() refuses fields nobody read
// (a misspelt name). "comment" is allowed in every object.
class SceneReader {
 public:
  SceneReader(const nlohmann::json& j, std::string path);

  bool has(const char* key) const;
  float number(const char* key, float lo, float hi) const;
  int integer(const char* key, int lo, int hi) const;
  std::string text(const char* key) const;
  std::array<float, 3> colour(const char* key) const;                        // RGB in [0, 1]
  std::array<float, 2> interval(const char* key, float lo, float hi) const;  // [a, b], a < b
  std::array<float, 2> pair(const char* key, float lo, float hi) const;      // any two values
  std::vector<float> numbers(const char* key, float lo, float hi) const;
  SceneReader object(const char* key) const;
  std::vector<SceneReader> objects(const char* key) const;  // an array of objects
  std::vector<std::string> keys() const;                    // field names, sorted, no "comment"
  void finish() const;

  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const;

 private:
  const nlohmann::json& at(const char* key) const;
  std::string child_path(const char* key) const;
  const nlohmann::json* j_;
  std::string path_;
  mutable std::set<std::string> seen_;
};

// A material of the scene: its texture, painted by the named pattern, and how many texels
// of it cover a metre along u and v.
struct Material {
  RasterTexture texture;
  float texels_per_metre_u = 0, texels_per_metre_v = 0;
};
// Paints one entry of "materials" (factory_textures.cpp).
Material paint_material(const SceneReader& m);

}  // namespace gwrl::envs::factory
