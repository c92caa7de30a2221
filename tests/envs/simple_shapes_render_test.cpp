// The Simple Shapes renderer against matplotlib reference images (tests/golden/simple_shapes,
// drawn by make_golden.py with Debian's matplotlib), and its geometry conventions.
#include "envs/simple_shapes_render.h"

#include <gtest/gtest.h>
#include <stb_image.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

namespace gwrl::envs::shapes {
namespace {

const std::string kGoldenDir = std::string(GWRL_SOURCE_DIR) + "/tests/golden/simple_shapes";

struct GoldenCase {
  ShapeState state;
  std::vector<uint8_t> image;  // [32, 32, 3]
  std::string file;
};

std::vector<GoldenCase> load_golden() {
  std::ifstream in(kGoldenDir + "/states.json");
  EXPECT_TRUE(in) << "missing " << kGoldenDir << "/states.json";
  const auto j = nlohmann::json::parse(in);
  std::vector<GoldenCase> cases;
  for (const auto& s : j.at("states")) {
    GoldenCase c;
    c.file = s.at("file").get<std::string>();
    c.state.cls = s.at("class").get<int>();
    c.state.x = s.at("x").get<float>();
    c.state.y = s.at("y").get<float>();
    c.state.size = s.at("size").get<float>();
    c.state.theta = s.at("theta").get<float>();
    for (int k = 0; k < 3; ++k) c.state.rgb[k] = uint8_t(s.at("rgb")[k].get<int>());
    int w = 0, h = 0, n = 0;
    uint8_t* data = stbi_load((kGoldenDir + "/" + c.file).c_str(), &w, &h, &n, 3);
    EXPECT_TRUE(data && w == kImageSize && h == kImageSize) << c.file;
    if (data) c.image.assign(data, data + size_t(w) * h * 3);
    stbi_image_free(data);
    cases.push_back(std::move(c));
  }
  return cases;
}

int max_abs_diff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  int m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(int(a[i]) - int(b[i])));
  return m;
}

double mae(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += std::abs(int(a[i]) - int(b[i]));
  return sum / double(a.size()) / 255.0;
}

// Mean absolute error over the golden set, on a 0..1 scale.
double golden_mae(EdgeMode mode, float shift_x = 0, bool verbose = false, int* worst = nullptr) {
  const auto cases = load_golden();
  double total = 0;
  if (worst) *worst = 0;
  for (const auto& c : cases) {
    ShapeState s = c.state;
    s.x += shift_x;
    std::vector<uint8_t> img(size_t(kImageSize) * kImageSize * 3);
    render_shape(s, kImageSize, img.data(), mode);
    const double e = mae(img, c.image);
    if (worst) *worst = std::max(*worst, max_abs_diff(img, c.image));
    if (verbose) std::printf("  %s class %d: MAE %.5f\n", c.file.c_str(), c.state.cls, e);
    total += e;
  }
  return total / double(cases.size());
}

TEST(SimpleShapesRender, MatchesMatplotlibGoldenImages) {
  int worst = 0;
  const double e = golden_mae(EdgeMode::kCoverage, 0, true, &worst);
  std::printf("golden MAE (coverage renderer): %.5f, worst pixel off by %d/255\n", e, worst);
  EXPECT_LT(e, 0.002);
  // Agg's integer blending is reproduced too, so no pixel is off by more than a few levels
  // (what is left comes from Agg's 1/256-pixel fixed-point cells).
  EXPECT_LE(worst, 3);
}

// The golden check must tell a coverage renderer from near misses.
TEST(SimpleShapesRender, GoldenCheckRejectsHardEdges) {
  const double e = golden_mae(EdgeMode::kThreshold);
  std::printf("golden MAE (thresholded edges): %.5f\n", e);
  EXPECT_GT(e, 0.002);
}

TEST(SimpleShapesRender, GoldenCheckRejectsHalfPixelShift) {
  const double e = golden_mae(EdgeMode::kCoverage, 0.5f);
  std::printf("golden MAE (half-pixel shift): %.5f\n", e);
  EXPECT_GT(e, 0.002);
}

}  // namespace
}  // namespace gwrl::envs::shapes
