// Tests of the Factory scene file (assets/factory/scene.json, embedded at build time): it
// parses, it is the shop floor the world had when it was written in C++ (frames byte for
// byte), and a malformed scene is refused with the path of the offending field.
#include <gtest/gtest.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "envs/assets.h"
#include "envs/factory_env.h"
#include "envs/factory_world.h"

namespace gwrl::envs {
namespace {

using nlohmann::json;

json embedded_scene() { return json::parse(embedded_asset("factory/scene.json")); }

// FNV-1a over the frames of 24 dataset items (seed 7) and of the four walls seen from the
// centre: a fingerprint of everything the scene puts on screen.
uint64_t frames_digest() {
  FactoryEnv env;
  uint64_t h = 1469598103934665603ull;
  auto add = [&](const std::vector<uint8_t>& bytes) {
    for (uint8_t b : bytes) h = (h ^ b) * 1099511628211ull;
  };
  std::vector<uint8_t> image(size_t(factory::kImageSize) * factory::kImageSize * 3);
  float attr[FactoryEnv::kAttrDim];
  for (uint64_t k = 0; k < 24; ++k) {
    Rng rng(mix_seed(7, k));
    env.sample_dataset_item(rng, attr, image.data(), nullptr);
    add(image);
  }
  RasterRenderer renderer(factory::kImageSize, FactoryEnv::kDefaultSamples);
  for (int i = 0; i < 4; ++i) {
    factory::State s;
    s.robot_heading = float(i) * 0.5f * factory::kPi;
    s.table_x = -3.0f, s.table_y = -3.0f;  // behind or beside: the walls fill the view
    factory::render(s, renderer, image.data());
    add(image);
  }
  return h;
}

std::string error_of(const json& scene) {
  try {
    factory::build_world(scene.dump());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FactoryScene, TheEmbeddedSceneParses) {
  const factory::World& w = factory::world();
  EXPECT_EQ(w.props.size(), 5u);
  EXPECT_EQ(w.textures.size(), 11u);
  EXPECT_EQ(w.triangles.size(), 62u);  // 5 props x 5 faces + floor + ceiling + 4 walls, x 2
  const factory::Prop& rack = w.props[0];
  EXPECT_FLOAT_EQ(rack.x0, 3.4f);
  EXPECT_FLOAT_EQ(rack.y1, -0.4f);
  EXPECT_FLOAT_EQ(rack.height, 2.0f);
  EXPECT_FLOAT_EQ(w.lighting.ambient, 0.55f);
  EXPECT_EQ(w.lighting.ceiling, 230);
  // Building again from the same text gives the same world.
  const factory::World again = factory::build_world(embedded_asset("factory/scene.json"));
  EXPECT_EQ(again.triangles.size(), w.triangles.size());
  for (size_t i = 0; i < w.textures.size(); ++i)
    EXPECT_EQ(again.textures[i].texels, w.textures[i].texels);
}

// The frames of the hall as it was defined in C++ before the scene file (commit 8366875),
// recomputed here from the scene file. Someone who changes the scene on purpose changes
// this number with it. Floating-point contraction and the renderer's AVX-512 path make the
// bytes depend on the instruction set, so the number holds for the build it was recorded
// with (-march=native on an AVX-512 machine, the project's); elsewhere
// tools/compare_renders.sh compares two binaries on the same machine instead.
TEST(FactoryScene, RendersTheSameFramesAsTheFormerBuiltInHall) {
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512VL__) && \
    defined(__AVX512VBMI__) && defined(__FMA__)
  const uint64_t digest = frames_digest();
  EXPECT_EQ(digest, 0x6c03b4a1c32681f2ull) << std::hex << "0x" << digest;
#else
  GTEST_SKIP() << "fingerprint recorded with AVX-512 and FMA; this build renders with other "
                  "instructions";
#endif
}

TEST(FactoryScene, AMalformedSceneIsRefusedWithThePathOfTheField) {
  EXPECT_NE(error_of(json::parse("{}")).find("factory scene"), std::string::npos);
  try {
    factory::build_world("{ not json");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
  struct Case {
    const char* pointer;  // JSON pointer of the value to change ("" removes nothing)
    json value;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"/format", "other", "'format' must be"},
      {"/version", 2, "version 2 is not supported"},
      {"/lighting/ambient", "bright", "lighting.ambient: must be a number (got \"bright\")"},
      {"/lighting/ambient", 1.5, "lighting.ambient: must be in [0, 1] (got 1.5)"},
      {"/props/1/height", -1, "props[1].height: must be in"},
      {"/props/0/x", json::array({4.0, 3.4}), "props[0]: 'x' must be [from, to] with from < to"},
      {"/props/2/material", "marble", "props[2]: 'material' names the material 'marble'"},
      {"/props/0/colour", json::array({1, 0, 0}), "props[0]: unknown field 'colour'"},
      {"/materials/wood/pattern", "velvet", "materials.wood: unknown pattern 'velvet'"},
      {"/materials/wood/texels", json::array({30, 32}),
       "materials.wood: 'texels' must be two powers of two"},
      {"/materials/north_wall/windows/z", json::array({1.35}),
       "materials.north_wall.windows: 'z' must hold 2 numbers"},
      {"/materials/east_wall/panels/1/colour", json::array({0.9, 2.0, 0.1}),
       "materials.east_wall.panels[1].colour[1]: must be in [0, 1] (got 2.0)"},
      {"/materials/concrete_floor/lane_loop/half_width", nullptr,
       "materials.concrete_floor.lane_loop.half_width: must be a number (got null)"},
      {"/walls/north", "brick", "walls: 'north' names the material 'brick'"},
  };
  for (const Case& c : cases) {
    json scene = embedded_scene();
    scene[json::json_pointer(c.pointer)] = c.value;
    const std::string err = error_of(scene);
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.pointer << ": " << err;
  }
  // A value of the wrong type, named by its path, as the settings' validator says it.
  {
    json scene = embedded_scene();
    scene["lighting"]["ceiling"] = 2.5;
    EXPECT_NE(error_of(scene).find("factory scene: lighting.ceiling: must be an integer (got 2.5)"),
              std::string::npos)
        << error_of(scene);
    scene = embedded_scene();
    scene["props"][0]["name"] = 7;
    EXPECT_NE(error_of(scene).find("factory scene: props[0].name: must be a string (got 7)"),
              std::string::npos)
        << error_of(scene);
  }
  json missing = embedded_scene();
  missing["materials"]["metal"].erase("seams");
  EXPECT_NE(error_of(missing).find("materials.metal: missing field 'seams'"), std::string::npos)
      << error_of(missing);
}

}  // namespace
}  // namespace gwrl::envs
