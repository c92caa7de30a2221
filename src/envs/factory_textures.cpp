// Procedural textures of the Factory hall (ours), painted at start-up from the materials of
// the scene file (assets/factory/scene.json): each material names a pattern coded here
// (concrete floor, ceiling, plaster, brick or cladding walls, planks, metal, rack, machine,
// cardboard) and gives its colours and dimensions. Features are kept coarse (>= 3 cm) so they
// do not alias; the grain and tint hashes are fixed so a scene always paints the same texels.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "envs/factory_scene.h"
#include "envs/factory_world.h"

namespace gwrl::envs::factory {
namespace {

struct Rgb {
  float r, g, b;
};
Rgb operator*(float s, Rgb c) { return {s * c.r, s * c.g, s * c.b}; }
Rgb mix(Rgb a, Rgb b, float t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}

float hash2(int x, int y, int seed) {
  uint32_t h = uint32_t(x) * 0x8da6b343u ^ uint32_t(y) * 0xd8163841u ^ uint32_t(seed) * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return float(h & 0xFFFFFFu) / float(0x1000000);
}

// Smooth value noise in [0, 1) with features of size `cell` metres.
float noise(float x, float y, float cell, int seed) {
  const float fx = x / cell, fy = y / cell;
  const int ix = int(std::floor(fx)), iy = int(std::floor(fy));
  float tx = fx - float(ix), ty = fy - float(iy);
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float a = hash2(ix, iy, seed), b = hash2(ix + 1, iy, seed);
  const float c = hash2(ix, iy + 1, seed), d = hash2(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

bool in_box(float x, float y, float x0, float y0, float x1, float y1) {
  return x >= x0 && x < x1 && y >= y0 && y < y1;
}

float dist_to_grid(float v, float period) {
  const float m = v - period * std::floor(v / period);
  return std::min(m, period - m);
}

// ---- reading the pieces of a material ---------------------------------------------------

constexpr float kBig = 1000.0f;  // bound of lengths and coordinates, metres

Rgb colour(const SceneReader& r, const char* key) {
  const auto c = r.colour(key);
  return {c[0], c[1], c[2]};
}

// A sum of value-noise terms, "grain": [{"amount", "cell", "seed"}, ...].
struct Grain {
  struct Term {
    float amount, cell;
    int seed;
  };
  std::vector<Term> terms;
  float at(float u, float v) const {
    float g = terms.empty() ? 0.0f : terms[0].amount * noise(u, v, terms[0].cell, terms[0].seed);
    for (size_t i = 1; i < terms.size(); ++i)
      g = g + terms[i].amount * noise(u, v, terms[i].cell, terms[i].seed);
    return g;
  }
};

Grain read_grain(const SceneReader& m) {
  Grain g;
  for (const SceneReader& t : m.objects("grain")) {
    g.terms.push_back(
        {t.number("amount", -1, 1), t.number("cell", 0.01f, kBig), t.integer("seed", 0, 1 << 30)});
    t.finish();
  }
  return g;
}

struct Tint {  // base + spread * a hash of a cell index, a per-brick or per-plank shade
  float base, spread;
  int seed;
};
Tint read_tint(const SceneReader& t, bool with_seed) {
  Tint out{t.number("base", 0, 2), t.number("spread", -2, 2), 0};
  if (with_seed) out.seed = t.integer("seed", 0, 1 << 30);
  t.finish();
  return out;
}

struct Hazard {  // diagonal stripes, dark a quarter of each period
  Rgb dark, light;
  Rgb at(float x, float y, float period) const {
    return dist_to_grid(x + y, period) < 0.25f * period ? dark : light;
  }
};
Hazard read_hazard(const SceneReader& r) { return {colour(r, "dark"), colour(r, "light")}; }

struct Box {
  float x0, y0, x1, y1;
  Rgb c;
  bool contains(float x, float y) const { return in_box(x, y, x0, y0, x1, y1); }
};

// ---- patterns -----------------------------------------------------------------------------
// Each reads its fields, then returns the texel function f(u, v) of the material's own
// coordinates (metres, v from the top of the texture).
using TexelFn = std::function<Rgb(float, float)>;

// Floor: the hall's floor, texture row 0 along the north wall; wx, wy are world coordinates.
TexelFn floor_pattern(const SceneReader& m) {
  const Rgb base = colour(m, "colour");
  const float brightness = m.number("brightness", 0, 2);
  const Grain grain = read_grain(m);
  const SceneReader st = m.object("stains"), se = m.object("seams"), lo = m.object("lane_loop");
  const SceneReader wk = m.object("walkway"), kc = m.object("keep_clear");
  const float stain_cell = st.number("cell", 0.01f, kBig), stain_at = st.number("threshold", 0, 1);
  const float stain_shade = st.number("shade", 0, 2);
  const int stain_seed = st.integer("seed", 0, 1 << 30);
  const float seam_period = se.number("period", 0.01f, kBig);
  const float seam_half = se.number("half_width", 0, kBig), seam_shade = se.number("shade", 0, 2);
  const float lane = lo.number("half_size", 0, kBig), half_line = lo.number("half_width", 0, kBig);
  const Rgb lane_colour = colour(lo, "colour");
  const float walk_x = wk.number("x", -kBig, kBig), walk_half = wk.number("half_width", 0, kBig);
  const float dash = wk.number("dash_period", 0.01f, kBig), gap = wk.number("gap_half", 0, kBig);
  const Rgb walk_colour = colour(wk, "colour");
  const float clear_half = kc.number("half_width", 0, kBig),
              clear_y = kc.number("y_below", -kBig, kBig);
  const float clear_stripe = kc.number("stripe_period", 0.01f, kBig);
  const Hazard hazard = read_hazard(kc);
  std::vector<Box> bays;
  for (const SceneReader& b : m.objects("bays")) {
    const auto x = b.interval("x", -kBig, kBig), y = b.interval("y", -kBig, kBig);
    bays.push_back({x[0], y[0], x[1], y[1], colour(b, "colour")});
    b.finish();
  }
  for (const SceneReader* r : {&st, &se, &lo, &wk, &kc}) r->finish();
  return [=](float u, float v) {
    const float wx = u - kHalfHall, wy = kHalfHall - v;
    Rgb c = (brightness + grain.at(u, v)) * base;
    if (noise(u, v, stain_cell, stain_seed) > stain_at) c = stain_shade * c;
    if (dist_to_grid(u, seam_period) < seam_half || dist_to_grid(v, seam_period) < seam_half)
      c = seam_shade * c;
    // A square loop around the middle, and a dashed walkway from it to the north wall.
    const bool on_loop =
        (std::abs(std::abs(wx) - lane) < half_line && std::abs(wy) < lane + half_line) ||
        (std::abs(std::abs(wy) - lane) < half_line && std::abs(wx) < lane + half_line);
    if (on_loop) c = lane_colour;
    if (std::abs(wx - walk_x) < walk_half && wy > lane && dist_to_grid(wy, dash) > gap)
      c = walk_colour;
    // The hatched keep-clear zone in front of the south door.
    if (wy < clear_y && std::abs(wx) < clear_half) c = hazard.at(wx, wy, clear_stripe);
    for (const Box& b : bays)
      if (b.contains(wx, wy)) c = b.c;
    return c;
  };
}

TexelFn ceiling_pattern(const SceneReader& m) {
  const Rgb base = colour(m, "colour");
  const float brightness = m.number("brightness", 0, 2);
  const Grain grain = read_grain(m);
  const SceneReader l = m.object("lights");
  const float period = l.number("period", 0.01f, kBig), offset = l.number("offset", -kBig, kBig);
  const auto half = l.pair("half_size", 0, kBig);
  const Rgb light = colour(l, "colour");
  l.finish();
  return [=](float u, float v) {
    Rgb c = (brightness + grain.at(u, v)) * base;
    if (dist_to_grid(u + offset, period) < half[0] && dist_to_grid(v + offset, period) < half[1])
      c = light;
    return c;
  };
}

// Walls: u in metres left to right as seen from inside, z = height. A wall is its pattern
// (plaster, brick, cladding), then in this order its optional bands, windows, door and
// panels, each painted over what is there.
struct WallFeatures {
  std::vector<Box> bands;  // x unused: [0, 0] .. [kBig, z]
  std::vector<Box> panels;
  struct Windows {
    std::vector<float> centres;
    float half_width, z0, z1, glass_half_width, glass_z0, glass_z1, from, span, mullion, transom;
    Rgb frame, low, high;
  };
  std::optional<Windows> windows;
  struct Door {
    float centre, half_width, height, shade, slat_period, slat_half_width, slat_shade;
    float frame_half_width, frame_height, frame_stripe;
    Rgb c;
    Hazard hazard;
  };
  std::optional<Door> door;

  Rgb paint(Rgb c, float u, float z) const {
    for (const Box& b : bands)
      if (z >= b.y0 && z < b.y1) c = b.c;
    if (windows) {
      const Windows& w = *windows;
      for (float cx : w.centres) {
        if (std::abs(u - cx) < w.half_width && z > w.z0 && z < w.z1) {
          c = w.frame;
          if (std::abs(u - cx) < w.glass_half_width && z > w.glass_z0 && z < w.glass_z1)
            c = mix(w.low, w.high, (z - w.from) / w.span);
          if (std::abs(u - cx) < w.mullion || std::abs(z - w.transom) < w.mullion) c = w.frame;
        }
      }
    }
    if (door) {
      const Door& d = *door;
      const float off = std::abs(u - d.centre);
      if (off < d.half_width && z < d.height) {
        c = (dist_to_grid(z, d.slat_period) < d.slat_half_width ? d.slat_shade : d.shade) * d.c;
      } else if (off < d.frame_half_width && z < d.frame_height) {
        c = d.hazard.at(u, z, d.frame_stripe);
      }
    }
    for (const Box& b : panels)
      if (b.contains(u, z)) c = b.c;
    return c;
  }
};

WallFeatures read_wall_features(const SceneReader& m) {
  WallFeatures f;
  if (m.has("bands"))
    for (const SceneReader& b : m.objects("bands")) {
      const auto z = b.interval("z", -kBig, kBig);
      f.bands.push_back({0, z[0], 0, z[1], colour(b, "colour")});
      b.finish();
    }
  if (m.has("windows")) {
    const SceneReader w = m.object("windows");
    const SceneReader g = w.object("glass_gradient");
    const auto z = w.interval("z", -kBig, kBig), gz = w.interval("glass_z", -kBig, kBig);
    f.windows = WallFeatures::Windows{w.numbers("centres", -kBig, kBig),
                                      w.number("half_width", 0, kBig),
                                      z[0],
                                      z[1],
                                      w.number("glass_half_width", 0, kBig),
                                      gz[0],
                                      gz[1],
                                      g.number("from", -kBig, kBig),
                                      g.number("span", 0.01f, kBig),
                                      w.number("mullion_half_width", 0, kBig),
                                      w.number("transom", -kBig, kBig),
                                      colour(w, "frame_colour"),
                                      colour(g, "low"),
                                      colour(g, "high")};
    g.finish();
    w.finish();
  }
  if (m.has("door")) {
    const SceneReader d = m.object("door");
    const SceneReader h = d.object("frame_stripes");
    f.door = WallFeatures::Door{d.number("centre", -kBig, kBig),
                                d.number("half_width", 0, kBig),
                                d.number("height", 0, kBig),
                                d.number("shade", 0, 2),
                                d.number("slat_period", 0.01f, kBig),
                                d.number("slat_half_width", 0, kBig),
                                d.number("slat_shade", 0, 2),
                                d.number("frame_half_width", 0, kBig),
                                d.number("frame_height", 0, kBig),
                                h.number("period", 0.01f, kBig),
                                colour(d, "colour"),
                                read_hazard(h)};
    h.finish();
    d.finish();
  }
  if (m.has("panels"))
    for (const SceneReader& p : m.objects("panels")) {
      if (p.has("name")) p.text("name");
      const auto u = p.interval("u", -kBig, kBig), z = p.interval("z", -kBig, kBig);
      f.panels.push_back({u[0], z[0], u[1], z[1], colour(p, "colour")});
      p.finish();
    }
  return f;
}

TexelFn plaster_pattern(const SceneReader& m, float height) {
  const Rgb base = colour(m, "colour");
  const float brightness = m.number("brightness", 0, 2);
  const Grain grain = read_grain(m);
  const WallFeatures f = read_wall_features(m);
  return [=](float u, float v) {
    const float z = height - v;
    return f.paint((brightness + grain.at(u, v)) * base, u, z);
  };
}

TexelFn brick_pattern(const SceneReader& m, float height) {
  const Rgb base = colour(m, "colour");
  const auto size = m.pair("brick", 0.01f, kBig);  // [length, course height]
  const Tint tint = read_tint(m.object("tint"), true);
  const SceneReader mo = m.object("mortar");
  const float mortar = mo.number("half_width", 0, kBig);
  const Rgb mortar_colour = colour(mo, "colour");
  mo.finish();
  const WallFeatures f = read_wall_features(m);
  const float brick = size[0], course = size[1];
  return [=](float u, float v) {
    const float z = height - v;
    const int row = int(std::floor(z / course));
    const float shifted = u + (row & 1 ? 0.5f * brick : 0.0f);  // half-brick bond
    const int col = int(std::floor(shifted / brick));
    const float shade = tint.base + tint.spread * hash2(col, row, tint.seed);
    Rgb c = shade * base;
    if (dist_to_grid(z, course) < mortar || dist_to_grid(shifted, brick) < mortar)
      c = mortar_colour;
    return f.paint(c, u, z);
  };
}

TexelFn cladding_pattern(const SceneReader& m, float height) {
  const Rgb base = colour(m, "colour");
  const SceneReader r = m.object("ribs");
  const float period = r.number("period", 0.01f, kBig), rib_base = r.number("base", 0, 2);
  const float depth = r.number("depth", -2, 2);
  r.finish();
  const WallFeatures f = read_wall_features(m);
  return [=](float u, float v) {
    const float z = height - v;
    const float rib = 0.5f + 0.5f * std::cos(2 * kPi * u / period);
    return f.paint((rib_base + depth * rib) * base, u, z);
  };
}

// Prop surfaces (typically 1 m x 1 m, repeated).
TexelFn planks_pattern(const SceneReader& m) {
  const Rgb base = colour(m, "colour");
  const float plank = m.number("plank", 0.01f, kBig);
  const Tint tint = read_tint(m.object("tint"), true);
  const Grain grain = read_grain(m);
  const SceneReader g = m.object("gap"), b = m.object("batten");
  const float gap = g.number("half_width", 0, kBig), gap_shade = g.number("shade", 0, 2);
  const float batten = b.number("half_width", 0, kBig);
  const float batten_period = b.number("period", 0.01f, kBig);
  const Rgb batten_colour = colour(b, "colour");
  g.finish();
  b.finish();
  return [=](float u, float v) {
    const int row = int(std::floor(v / plank));
    Rgb c = (tint.base + tint.spread * hash2(row, 0, tint.seed) + grain.at(u, v)) * base;
    if (dist_to_grid(v, plank) < gap) c = gap_shade * c;
    if (dist_to_grid(u, batten_period) < batten) c = batten_colour;
    return c;
  };
}

TexelFn metal_pattern(const SceneReader& m) {
  const Rgb base = colour(m, "colour");
  const float brightness = m.number("brightness", 0, 2);
  const Grain grain = read_grain(m);
  const SceneReader s = m.object("seams"), h = m.object("handle");
  const float seam_period = s.number("period", 0.01f, kBig), seam = s.number("half_width", 0, kBig);
  const Rgb seam_colour = colour(s, "colour");
  const float hu = h.number("u", -kBig, kBig), hv = h.number("v", -kBig, kBig);
  const auto half = h.pair("half_size", 0, kBig);
  const Rgb handle = colour(h, "colour");
  s.finish();
  h.finish();
  return [=](float u, float v) {
    Rgb c = (brightness + grain.at(u, v)) * base;
    if (dist_to_grid(u, seam_period) < seam) c = seam_colour;
    if (std::abs(u - hu) < half[0] && std::abs(v - hv) < half[1]) c = handle;
    return c;
  };
}

TexelFn rack_pattern(const SceneReader& m) {
  const SceneReader f = m.object("frame"), b = m.object("boxes");
  const float upright = f.number("upright_period", 0.01f, kBig);
  const float upright_half = f.number("upright_half_width", 0, kBig);
  const float shelf = f.number("shelf_period", 0.01f, kBig);
  const float shelf_half = f.number("shelf_half_width", 0, kBig);
  const Rgb frame = colour(f, "colour");
  const float width = b.number("width", 0.01f, kBig), gap = b.number("gap_half_width", 0, kBig);
  const float empty = b.number("empty_fraction", 0, 1);
  const Rgb empty_colour = colour(b, "empty_colour"), box_colour = colour(b, "colour");
  const Tint tint = read_tint(b.object("tint"), false);
  const std::vector<float> seeds = b.numbers("seeds", 0, float(1 << 30));
  if (seeds.size() != 2) b.fail("'seeds' must hold 2 numbers (empty slots, box shades)");
  f.finish();
  b.finish();
  return [=](float u, float v) {
    if (dist_to_grid(u, upright) < upright_half || dist_to_grid(v, shelf) < shelf_half)
      return frame;
    const int box = int(std::floor(u / width)) + 7 * int(std::floor(v / shelf));
    if (dist_to_grid(u, width) < gap || hash2(box, 1, int(seeds[0])) < empty) return empty_colour;
    return (tint.base + tint.spread * hash2(box, 2, int(seeds[1]))) * box_colour;
  };
}

TexelFn machine_pattern(const SceneReader& m) {
  const Rgb base = colour(m, "colour");
  const SceneReader vt = m.object("vents"), hb = m.object("hazard_band");
  const float period = vt.number("period", 0.01f, kBig), width = vt.number("width", 0, kBig);
  const auto vv = vt.interval("v", -kBig, kBig);
  const Rgb vent = colour(vt, "colour");
  const float band_v = hb.number("v_above", -kBig, kBig);
  const float stripe = hb.number("stripe_period", 0.01f, kBig);
  const Hazard hazard = read_hazard(hb);
  vt.finish();
  hb.finish();
  return [=](float u, float v) {
    Rgb c = base;
    if (in_box(dist_to_grid(u, period), v, 0.0f, vv[0], width, vv[1])) c = vent;
    if (v > band_v) c = hazard.at(u, v, stripe);
    return c;
  };
}

TexelFn cardboard_pattern(const SceneReader& m) {
  const Rgb base = colour(m, "colour");
  const float brightness = m.number("brightness", 0, 2);
  const Grain grain = read_grain(m);
  const SceneReader e = m.object("edges"), t = m.object("tape");
  const auto period = e.pair("period", 0.01f, kBig);  // [along u, along v]
  const float edge = e.number("half_width", 0, kBig);
  const Rgb edge_colour = colour(e, "colour");
  const float tape_offset = t.number("offset", 0, kBig), tape = t.number("half_width", 0, kBig);
  const Rgb tape_colour = colour(t, "colour");
  e.finish();
  t.finish();
  return [=](float u, float v) {
    Rgb c = (brightness + grain.at(u, v)) * base;
    if (dist_to_grid(u, period[0]) < edge || dist_to_grid(v, period[1]) < edge) c = edge_colour;
    if (std::abs(dist_to_grid(u, period[0]) - tape_offset) < tape) c = tape_colour;
    return c;
  };
}

// Paints a texture of 2^lw x 2^lh texels covering `w` x `h` metres; `f(x, y)` gets the
// texel centre in metres, y from the top.
RasterTexture paint(int lw, int lh, float w, float h, const TexelFn& f) {
  RasterTexture t(lw, lh);
  for (int ty = 0; ty < t.height(); ++ty)
    for (int tx = 0; tx < t.width(); ++tx) {
      const Rgb c =
          f((float(tx) + 0.5f) * w / float(t.width()), (float(ty) + 0.5f) * h / float(t.height()));
      t.set(tx, ty, c.r, c.g, c.b);
    }
  return t;
}

}  // namespace

Material paint_material(const SceneReader& m) {
  const std::string pattern = m.text("pattern");
  const auto size = m.pair("size", 0.01f, kBig);  // metres covered by one copy, [u, v]
  const auto texels = m.pair("texels", 1, 4096);
  int lw = 0, lh = 0;
  while ((1 << lw) < int(texels[0])) ++lw;
  while ((1 << lh) < int(texels[1])) ++lh;
  if (float(1 << lw) != texels[0] || float(1 << lh) != texels[1]) {
    char got[64];
    std::snprintf(got, sizeof got, "%g, %g", double(texels[0]), double(texels[1]));
    m.fail(std::string("'texels' must be two powers of two (1 to 4096), got ") + got);
  }
  TexelFn f;
  if (pattern == "floor")
    f = floor_pattern(m);
  else if (pattern == "ceiling")
    f = ceiling_pattern(m);
  else if (pattern == "plaster")
    f = plaster_pattern(m, size[1]);
  else if (pattern == "brick")
    f = brick_pattern(m, size[1]);
  else if (pattern == "cladding")
    f = cladding_pattern(m, size[1]);
  else if (pattern == "planks")
    f = planks_pattern(m);
  else if (pattern == "metal")
    f = metal_pattern(m);
  else if (pattern == "rack")
    f = rack_pattern(m);
  else if (pattern == "machine")
    f = machine_pattern(m);
  else if (pattern == "cardboard")
    f = cardboard_pattern(m);
  else
    m.fail("unknown pattern '" + pattern +
           "' (known: floor, ceiling, plaster, brick, cladding, planks, metal, rack, machine, "
           "cardboard)");
  m.finish();
  Material out;
  out.texture = paint(lw, lh, size[0], size[1], f);
  out.texels_per_metre_u = float(1 << lw) / size[0];
  out.texels_per_metre_v = float(1 << lh) / size[1];
  return out;
}

}  // namespace gwrl::envs::factory
