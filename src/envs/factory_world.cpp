// The Factory hall (docs/design.md section 3, ours): static geometry (floor, ceiling, four
// walls, props) in world space built once from the scene file, the table mesh built per frame,
// collision tests and the robot camera. Lighting is one directional light plus ambient, baked
// per face.
#include "envs/factory_world.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "envs/assets.h"
#include "envs/factory_scene.h"

namespace gwrl::envs::factory {
namespace {

uint8_t face_light(const Lighting& lit, Vec3 normal) {
  const float l = lit.ambient + lit.diffuse * std::max(0.0f, dot(normalized(normal), lit.to_light));
  return uint8_t(std::lround(std::clamp(l, 0.0f, 1.0f) * 255.0f));
}

// Adds the quad p0 p1 p2 p3 (in order around it) with texture coordinates, facing `normal`.
void add_quad(std::vector<RasterTriangle>& out, const Lighting& lit, const std::array<Vec3, 4>& p,
              const std::array<float, 4>& u, const std::array<float, 4>& v, Vec3 normal,
              int texture, uint8_t object, int light = -1) {
  const uint8_t l = light >= 0 ? uint8_t(light) : face_light(lit, normal);
  const bool flip = dot(cross(p[1] - p[0], p[2] - p[0]), normal) < 0;
  const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
  for (const auto& idx : tri) {
    RasterTriangle t;
    for (int k = 0; k < 3; ++k) {
      const int i = idx[flip ? 2 - k : k];
      t.p[k] = p[size_t(i)];
      t.u[k] = u[size_t(i)];
      t.v[k] = v[size_t(i)];
    }
    t.texture = texture;
    t.light = l;
    t.object = object;
    out.push_back(t);
  }
}

// A box of half extents (hx, hy) centred at (cx, cy), rotated by `yaw`, spanning z0..z1:
// four sides and the top (the bottom is never seen from 1.1 m up). Side textures run
// along each face from left to right as seen from outside, v from the top down.
void add_box(std::vector<RasterTriangle>& out, const Lighting& lit, float cx, float cy, float hx,
             float hy, float yaw, float z0, float z1, int texture, float tu, float tv,
             uint8_t object, bool top = true) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  auto at = [&](float lx, float ly, float z) {
    return Vec3{cx + c * lx - s * ly, cy + s * lx + c * ly, z};
  };
  const float lx[4] = {hx, -hx, -hx, hx};  // corners counter-clockwise from (+,+)
  const float ly[4] = {hy, hy, -hy, -hy};
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    const Vec3 a = at(lx[i], ly[i], 0), b = at(lx[j], ly[j], 0);
    const Vec3 edge = b - a;
    const Vec3 normal = {edge.y, -edge.x, 0};  // outward for a counter-clockwise outline
    const float len = std::sqrt(dot(edge, edge));
    // Seen from outside, a counter-clockwise outline runs left to right: u grows from a to b.
    const Vec3 a0{a.x, a.y, z0}, b0{b.x, b.y, z0}, b1{b.x, b.y, z1}, a1{a.x, a.y, z1};
    const float vb = (z1 - z0) * tv;
    add_quad(out, lit, {a0, b0, b1, a1}, {0, len * tu, len * tu, 0}, {vb, vb, 0, 0}, normal,
             texture, object);
  }
  if (top) {
    std::array<Vec3, 4> p;
    std::array<float, 4> u, v;
    for (int i = 0; i < 4; ++i) {
      p[size_t(i)] = at(lx[i], ly[i], z1);
      u[size_t(i)] = (lx[i] + hx) * tu;
      v[size_t(i)] = (hy - ly[i]) * tv;
    }
    add_quad(out, lit, p, u, v, {0, 0, 1}, texture, object);
  }
}

// The scene's materials, painted, and the texels per metre of each, by name.
struct Materials {
  std::map<std::string, int> index;
  std::vector<float> tu, tv;
  int find(const SceneReader& r, const char* key) const {
    const std::string name = r.text(key);
    auto it = index.find(name);
    if (it == index.end())
      r.fail("'" + std::string(key) + "' names the material '" + name +
             "', which \"materials\" does not define");
    return it->second;
  }
};

Lighting read_lighting(const SceneReader& r) {
  Lighting lit;
  lit.ambient = r.number("ambient", 0, 1);
  lit.diffuse = r.number("diffuse", 0, 1);
  const std::vector<float> d = r.numbers("towards_light", -1e3f, 1e3f);
  if (d.size() != 3 || d[0] * d[0] + d[1] * d[1] + d[2] * d[2] == 0)
    r.fail("'towards_light' must be a non-zero direction of 3 numbers");
  lit.to_light = normalized({d[0], d[1], d[2]});
  lit.ceiling = uint8_t(r.integer("ceiling", 0, 255));
  r.finish();
  return lit;
}

std::vector<Prop> read_props(const SceneReader& top, const Materials& m) {
  std::vector<Prop> props;
  for (const SceneReader& p : top.objects("props")) {
    if (p.has("name")) p.text("name");
    const auto x = p.interval("x", -kHalfHall, kHalfHall),
               y = p.interval("y", -kHalfHall, kHalfHall);
    props.push_back(
        {x[0], y[0], x[1], y[1], p.number("height", 0.01f, kWallHeight), m.find(p, "material")});
    p.finish();
  }
  return props;
}

World assemble_world(const SceneReader& top) {
  World w;
  Materials m;
  const SceneReader materials = top.object("materials");
  for (const std::string& name : materials.keys()) {
    Material painted = paint_material(materials.object(name.c_str()));
    m.index[name] = int(w.textures.size());
    w.textures.push_back(std::move(painted.texture));
    m.tu.push_back(painted.texels_per_metre_u);
    m.tv.push_back(painted.texels_per_metre_v);
  }
  materials.finish();
  w.lighting = read_lighting(top.object("lighting"));
  w.props = read_props(top, m);
  const int floor = m.find(top, "floor"), ceiling = m.find(top, "ceiling");
  const SceneReader wall_names = top.object("walls");
  const int north = m.find(wall_names, "north"), east = m.find(wall_names, "east");
  const int south = m.find(wall_names, "south"), west = m.find(wall_names, "west");
  wall_names.finish();
  top.finish();

  const Lighting& lit = w.lighting;
  const float h = kHalfHall, z = kWallHeight;
  auto tu = [&](int t) { return m.tu[size_t(t)]; };
  auto tv = [&](int t) { return m.tv[size_t(t)]; };
  auto& tris = w.triangles;
  for (const Prop& p : w.props)
    add_box(tris, lit, 0.5f * (p.x0 + p.x1), 0.5f * (p.y0 + p.y1), 0.5f * (p.x1 - p.x0),
            0.5f * (p.y1 - p.y0), 0.0f, 0.0f, p.height, p.texture, tu(p.texture), tv(p.texture), 0);
  // Floor and ceiling: u east, v south (row 0 of the texture is the north edge).
  {
    const float fu = tu(floor), fv = tv(floor);
    add_quad(tris, lit, {Vec3{-h, -h, 0}, Vec3{h, -h, 0}, Vec3{h, h, 0}, Vec3{-h, h, 0}},
             {0, 2 * h * fu, 2 * h * fu, 0}, {2 * h * fv, 2 * h * fv, 0, 0}, {0, 0, 1}, floor, 0);
    const float cu = tu(ceiling), cv = tv(ceiling);
    add_quad(tris, lit, {Vec3{-h, -h, z}, Vec3{h, -h, z}, Vec3{h, h, z}, Vec3{-h, h, z}},
             {0, 2 * h * cu, 2 * h * cu, 0}, {2 * h * cv, 2 * h * cv, 0, 0}, {0, 0, -1}, ceiling, 0,
             lit.ceiling);
  }
  // Walls, seen from inside: u runs left to right, v from the top down.
  struct WallSpec {
    Vec3 left, right;  // bottom corners as seen from inside
    Vec3 normal;
    int texture;
  };
  const WallSpec walls[4] = {
      {{-h, h, 0}, {h, h, 0}, {0, -1, 0}, north},
      {{h, h, 0}, {h, -h, 0}, {-1, 0, 0}, east},
      {{h, -h, 0}, {-h, -h, 0}, {0, 1, 0}, south},
      {{-h, -h, 0}, {-h, h, 0}, {1, 0, 0}, west},
  };
  for (const WallSpec& ws : walls) {
    const float wu = 2 * h * tu(ws.texture), wv = z * tv(ws.texture);
    add_quad(tris, lit, {ws.left, ws.right, ws.right + Vec3{0, 0, z}, ws.left + Vec3{0, 0, z}},
             {0, wu, wu, 0}, {wv, wv, 0, 0}, ws.normal, ws.texture, 0);
  }
  return w;
}

float point_box_distance(float x, float y, const Prop& p) {
  const float dx = std::max({p.x0 - x, 0.0f, x - p.x1});
  const float dy = std::max({p.y0 - y, 0.0f, y - p.y1});
  return std::sqrt(dx * dx + dy * dy);
}

float point_segment_distance(float px, float py, float ax, float ay, float bx, float by) {
  const float ex = bx - ax, ey = by - ay;
  const float len2 = ex * ex + ey * ey;
  const float t = len2 > 0 ? std::clamp(((px - ax) * ex + (py - ay) * ey) / len2, 0.0f, 1.0f) : 0;
  const float dx = px - (ax + t * ex), dy = py - (ay + t * ey);
  return std::sqrt(dx * dx + dy * dy);
}

std::array<std::array<float, 2>, 4> table_corners(float x, float y, float rotation) {
  const float c = std::cos(rotation), s = std::sin(rotation);
  const float hx = 0.5f * kTableLength, hy = 0.5f * kTableWidth;
  const float lx[4] = {hx, -hx, -hx, hx}, ly[4] = {hy, hy, -hy, -hy};
  std::array<std::array<float, 2>, 4> out;
  for (int i = 0; i < 4; ++i)
    out[size_t(i)] = {x + c * lx[i] - s * ly[i], y + s * lx[i] + c * ly[i]};
  return out;
}

using Corners = std::array<std::array<float, 2>, 4>;

// Whether two convex quadrilaterals overlap (separating-axis test over their edge normals).
bool quads_overlap(const Corners& a, const Corners& b) {
  for (const Corners* poly : {&a, &b}) {
    for (int i = 0; i < 4; ++i) {
      const auto& p = (*poly)[size_t(i)];
      const auto& q = (*poly)[size_t((i + 1) % 4)];
      const float nx = q[1] - p[1], ny = p[0] - q[0];
      float amin = 1e30f, amax = -1e30f, bmin = 1e30f, bmax = -1e30f;
      for (int k = 0; k < 4; ++k) {
        const float pa = nx * a[size_t(k)][0] + ny * a[size_t(k)][1];
        const float pb = nx * b[size_t(k)][0] + ny * b[size_t(k)][1];
        amin = std::min(amin, pa), amax = std::max(amax, pa);
        bmin = std::min(bmin, pb), bmax = std::max(bmax, pb);
      }
      if (amax < bmin || bmax < amin) return false;
    }
  }
  return true;
}

// Distance between the table footprint (a rotated rectangle) and a prop's box; 0 when they
// overlap. For disjoint convex polygons the closest pair is a corner of one and an edge of
// the other.
float table_box_distance(float x, float y, float rotation, const Prop& p) {
  const Corners tc = table_corners(x, y, rotation);
  const Corners bc = {{{p.x1, p.y1}, {p.x0, p.y1}, {p.x0, p.y0}, {p.x1, p.y0}}};
  if (quads_overlap(tc, bc)) return 0.0f;
  float d = 1e30f;
  for (int i = 0; i < 4; ++i) {
    for (const auto& [from, to] : {std::pair{&tc, &bc}, std::pair{&bc, &tc}}) {
      const auto& a = (*to)[size_t(i)];
      const auto& b = (*to)[size_t((i + 1) % 4)];
      for (const auto& c : *from)
        d = std::min(d, point_segment_distance(c[0], c[1], a[0], a[1], b[0], b[1]));
    }
  }
  return d;
}

}  // namespace

World build_world(std::string_view scene_json) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(scene_json);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(std::string("factory scene: not valid JSON: ") + e.what());
  }
  const SceneReader top(doc, "");
  if (top.text("format") != "gwrl-factory-scene")
    top.fail("'format' must be \"gwrl-factory-scene\"");
  if (const int version = top.integer("version", 1, 1 << 20); version != 1)
    top.fail("version " + std::to_string(version) + " is not supported (this program reads 1)");
  return assemble_world(top);
}

const World& world() {
  static const World w = [] {
    try {
      return build_world(embedded_asset("factory/scene.json"));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string(e.what()) +
                               " (in assets/factory/scene.json, embedded at build time)");
    }
  }();
  return w;
}

float table_footprint_distance(const State& s, float x, float y) {
  const float c = std::cos(s.table_rotation), sn = std::sin(s.table_rotation);
  const float dx = x - s.table_x, dy = y - s.table_y;
  const float lx = std::abs(c * dx + sn * dy) - 0.5f * kTableLength;
  const float ly = std::abs(-sn * dx + c * dy) - 0.5f * kTableWidth;
  const float ox = std::max(lx, 0.0f), oy = std::max(ly, 0.0f);
  return std::sqrt(ox * ox + oy * oy);
}

bool robot_collides(float x, float y) {
  const float lim = kHalfHall - kRobotRadius;
  if (std::abs(x) > lim || std::abs(y) > lim) return true;
  for (const Prop& p : world().props)
    if (point_box_distance(x, y, p) < kRobotRadius) return true;
  return false;
}

bool robot_reached_table(const State& s) {
  return table_footprint_distance(s, s.robot_x, s.robot_y) <= kRobotRadius + kSuccessMargin;
}

bool table_placement_valid(float x, float y, float rotation) {
  const float lim = kHalfHall - kTableMargin;
  for (const auto& c : table_corners(x, y, rotation))
    if (std::abs(c[0]) > lim || std::abs(c[1]) > lim) return false;
  for (const Prop& p : world().props)
    if (table_box_distance(x, y, rotation, p) < kTableMargin) return false;
  return true;
}

void hue_to_rgb(float hue, float rgb[3]) {
  float h = hue - std::floor(hue);
  h *= 6.0f;
  const int sector = std::min(5, int(h));
  const float f = h - float(sector);
  const float up = f, down = 1.0f - f;
  const float table[6][3] = {{1, up, 0},   {down, 1, 0}, {0, 1, up},
                             {0, down, 1}, {up, 0, 1},   {1, 0, down}};
  for (int k = 0; k < 3; ++k) rgb[k] = table[sector][k];
}

RasterCamera robot_camera(const State& s, int size) {
  return RasterCamera::look({s.robot_x, s.robot_y, kCameraHeight}, s.robot_heading, kCameraPitch,
                            kFieldOfView, size);
}

std::vector<RasterTriangle> table_triangles(const State& s) {
  std::vector<RasterTriangle> tris;
  tris.reserve(42);
  constexpr float kTop = 0.04f, kLeg = 0.05f, kInset = 0.05f;
  const float hx = 0.5f * kTableLength, hy = 0.5f * kTableWidth;
  const Lighting& lit = world().lighting;
  add_box(tris, lit, s.table_x, s.table_y, hx, hy, s.table_rotation, kTableHeight - kTop,
          kTableHeight, 0, 0, 0, kTableObject);
  const float c = std::cos(s.table_rotation), sn = std::sin(s.table_rotation);
  const float lx = hx - kInset - 0.5f * kLeg, ly = hy - kInset - 0.5f * kLeg;
  for (int i = 0; i < 4; ++i) {
    const float ox = (i & 1) ? lx : -lx, oy = (i & 2) ? ly : -ly;
    add_box(tris, lit, s.table_x + c * ox - sn * oy, s.table_y + sn * ox + c * oy, 0.5f * kLeg,
            0.5f * kLeg, s.table_rotation, 0.0f, kTableHeight - kTop, 0, 0, 0, kTableObject, false);
  }
  return tris;
}

int render(const State& s, RasterRenderer& renderer, uint8_t* rgb) {
  const World& w = world();
  const RasterCamera camera = robot_camera(s, renderer.internal_size());
  renderer.clear(0);
  float colour[3];
  hue_to_rgb(s.table_hue, colour);
  RasterTexture table_texture(0, 0);
  table_texture.set(0, 0, colour[0], colour[1], colour[2]);
  // Nearer things first (table, props, then the enclosing hall) so that the depth test
  // rejects hidden samples before they are textured.
  const std::vector<RasterTriangle> table = table_triangles(s);
  renderer.draw(camera, table, std::span<const RasterTexture>(&table_texture, 1));
  renderer.draw(camera, w.triangles, w.textures);
  renderer.resolve(rgb);
  return renderer.count_object_pixels(kTableObject);
}

bool table_may_be_visible(const State& s) {
  const RasterCamera camera = robot_camera(s, kImageSize);
  const float r =
      std::sqrt(0.25f * kTableLength * kTableLength + 0.25f * kTableWidth * kTableWidth +
                0.25f * kTableHeight * kTableHeight);
  const Vec3 c = camera.to_camera({s.table_x, s.table_y, 0.5f * kTableHeight});
  if (c.z < -r) return false;
  const float half = 0.5f * kFieldOfView;
  const float ca = std::cos(half), sa = std::sin(half);
  // Signed distances outside the four side planes of the frustum.
  if (c.x * ca - c.z * sa > r || -c.x * ca - c.z * sa > r) return false;
  if (c.y * ca - c.z * sa > r || -c.y * ca - c.z * sa > r) return false;
  return true;
}

}  // namespace gwrl::envs::factory
