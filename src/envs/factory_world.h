// The Factory world of docs/design.md section 3 (ours: the authors' Webots world is not public):
// an 8 m x 8 m hall with four distinct walls, fixed props, a robot disc carrying a camera and
// a coloured table. Holds the task's dimensions (in code: the env and its attributes depend on
// them), the collision geometry and the scene rendering; the shop floor itself (props,
// materials, light) is the scene file assets/factory/scene.json, embedded at build time.
// Conventions (docs/factory.md): x east, y north, z up; heading 0 along +x, counter-clockwise
// positive; image row 0 at the top.
#pragma once

#include <cstdint>
#include <numbers>
#include <string_view>
#include <vector>

#include "envs/raster_renderer.h"

namespace gwrl::envs::factory {

inline constexpr float kPi = std::numbers::pi_v<float>;
inline constexpr float kHalfHall = 4.0f;  // x, y in [-4, 4]
inline constexpr float kWallHeight = 3.0f;
inline constexpr float kRobotRadius = 0.27f;
inline constexpr float kCameraHeight = 1.1f;
inline constexpr float kCameraPitch = 15.0f * kPi / 180.0f;  // downwards
inline constexpr float kFieldOfView = 60.0f * kPi / 180.0f;  // horizontal (= vertical)
inline constexpr int kImageSize = 128;
inline constexpr float kTableLength = 1.2f;  // along the table's own x axis
inline constexpr float kTableWidth = 0.7f;
inline constexpr float kTableHeight = 0.75f;
inline constexpr float kTableMargin = 0.3f;     // clearance of the table from walls and props
inline constexpr float kSuccessMargin = 0.15f;  // robot disc to table footprint
inline constexpr uint8_t kTableObject = 1;      // id in the renderer's object buffer

// The robot pose and the table (position, rotation in [0, pi), hue in [0, 1)).
struct State {
  float robot_x = 0, robot_y = 0, robot_heading = 0;
  float table_x = 0, table_y = 0, table_rotation = 0, table_hue = 0;
};

// A fixed prop: an axis-aligned box standing on the floor.
struct Prop {
  float x0, y0, x1, y1, height;
  int texture;
};

// Baked lighting: ambient + diffuse * max(0, n . to_light) per face; the ceiling is fixed.
struct Lighting {
  float ambient = 0, diffuse = 0;
  Vec3 to_light;          // unit vector towards the light
  uint8_t ceiling = 255;  // brightness of the ceiling / 255
};

// The static scene: textures (one per material), world-space triangles, props, lighting.
struct World {
  std::vector<RasterTexture> textures;
  std::vector<RasterTriangle> triangles;
  std::vector<Prop> props;
  Lighting lighting;
};
// Builds the world from a scene file's text (assets/factory/scene.json, docs/factory.md).
// Throws std::invalid_argument naming the offending field for a malformed scene.
World build_world(std::string_view scene_json);
// The world of the scene embedded at build time, built on first use.
const World& world();

// Geometry -----------------------------------------------------------------------------
// Distance from a point to the table's footprint (0 inside).
float table_footprint_distance(const State& s, float x, float y);
// Whether the robot disc at (x, y) overlaps a wall or a prop.
bool robot_collides(float x, float y);
// Whether the robot disc is within kSuccessMargin of the table's footprint.
bool robot_reached_table(const State& s);
// Whether the table keeps kTableMargin from the walls and every prop.
bool table_placement_valid(float x, float y, float rotation);
// Pure hue (HSV with S = V = 1) as RGB in [0, 1].
void hue_to_rgb(float hue, float rgb[3]);

// Rendering ----------------------------------------------------------------------------
// The camera of the robot in state `s` for an image of `size` pixels.
RasterCamera robot_camera(const State& s, int size);
// The table's triangles (object kTableObject, texture index 0 of its own texture list).
std::vector<RasterTriangle> table_triangles(const State& s);
// Renders the robot's view into `rgb` ([kImageSize, kImageSize, 3], may be null) and returns
// the number of output pixels showing some of the table.
int render(const State& s, RasterRenderer& renderer, uint8_t* rgb);
// Whether any corner of the table's bounding box lies inside the view frustum, or the box
// straddles it: a cheap test that is false only when the table cannot be visible.
bool table_may_be_visible(const State& s);

}  // namespace gwrl::envs::factory
