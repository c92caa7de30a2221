// Renders a Simple Shapes state the way the authors' matplotlib drawing does (Agg
// backend): outline in axes units with y up, the egg's cubic Beziers flattened with Agg's
// curve4_div subdivision, filled with exact area coverage over a black background and
// blended with Agg's 8-bit arithmetic (golden check: tests/golden/simple_shapes).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "envs/simple_shapes_state.h"

namespace gwrl::envs::shapes {

struct Point {
  double x, y;
};

// How edge pixels are filled: exact area coverage (what Agg does), or a hard threshold at
// half coverage (kept only so tests can show the golden check tells the two apart).
enum class EdgeMode { kCoverage, kThreshold };

// The shape's outline in axes units (y up, 0..image_size), before flattening: the unit-box
// corners of the polygons, or for the egg the 13 Bezier points (start + 4 x 3 controls).
std::vector<Point> shape_control_points(const ShapeState& s);

// The closed outline in device pixels (x right, y down, image row = image_size - y), the
// egg flattened into line segments. Writes into `out` (cleared first).
void shape_outline(const ShapeState& s, int image_size, std::vector<Point>& out);

// Coverage in [0, 1] of each pixel by a closed polygon in device pixels (non-zero winding
// for simple polygons). `coverage` is [image_size, image_size], row 0 at the top.
void polygon_coverage(std::span<const Point> polygon, int image_size, float* coverage);

// Draws the shape over black into `rgb` [image_size, image_size, 3].
void render_shape(const ShapeState& s, int image_size, uint8_t* rgb,
                  EdgeMode mode = EdgeMode::kCoverage);

}  // namespace gwrl::envs::shapes
