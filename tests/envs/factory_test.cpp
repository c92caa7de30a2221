// Tests of the Factory environment (docs/design.md section 3): camera geometry, wall looks,
// termination and reward, attribute coding, reset and dataset sampling, determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "envs/factory_env.h"

namespace gwrl::envs {
namespace {

using factory::State;
constexpr float kPi = std::numbers::pi_v<float>;

State make_state(float rx, float ry, float heading, float tx, float ty, float rot,
                 float hue = 0.3f) {
  State s;
  s.robot_x = rx, s.robot_y = ry, s.robot_heading = heading;
  s.table_x = tx, s.table_y = ty, s.table_rotation = rot, s.table_hue = hue;
  return s;
}

struct TableView {
  int samples = 0;    // samples (of the 256x256 supersampled frame) showing the table
  double column = 0;  // centroid, in output pixel units (image centre = 64)
  double row = 0;
};

TableView view_table(const State& s) {
  RasterRenderer renderer(factory::kImageSize, 2);
  factory::render(s, renderer, nullptr);
  TableView v;
  const int n = renderer.internal_size();
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      if (renderer.objects()[size_t(y) * n + x] == factory::kTableObject) {
        ++v.samples;
        v.column += (x + 0.5) / 2.0;
        v.row += (y + 0.5) / 2.0;
      }
  if (v.samples) v.column /= v.samples, v.row /= v.samples;
  return v;
}

std::vector<uint8_t> render_state(const State& s) {
  FactoryEnv env;
  env.set_state(s);
  std::vector<uint8_t> image(size_t(128) * 128 * 3);
  env.render_view(image.data());
  return image;
}

double mean_abs_diff(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += std::abs(int(a[i]) - int(b[i]));
  return sum / double(a.size());
}

TEST(FactoryEnv, InterfaceValues) {
  FactoryEnv env;
  EXPECT_EQ(env.name(), "factory");
  EXPECT_FALSE(env.action_space().discrete);
  EXPECT_EQ(env.action_space().n, 2);
  EXPECT_EQ(env.attr_dim(), 10);
  EXPECT_EQ(env.image_size(), 128);
  EXPECT_EQ(env.max_steps(), 300);
  EXPECT_EQ(env.state_names().size(), 7u);
  EXPECT_EQ(env.state().size(), 7u);
}

// The camera model written out independently: pinhole, focal = 64 / tan(30 deg), pitched
// down 15 deg at 1.1 m. A point at horizontal distance rho, bearing phi (left > 0) and
// height h lands at column 64 - f rho sin(phi) / zc and row 64 - f yc / zc, with
// zc = rho cos(phi) cos p + (1.1 - h) sin p and yc = rho cos(phi) sin p - (1.1 - h) cos p.
const double kFocal = 64.0 / std::tan(kPi / 6), kPitch = kPi / 12;
double projected_column(double rho, double phi, double h) {
  const double zc = rho * std::cos(phi) * std::cos(kPitch) + (1.1 - h) * std::sin(kPitch);
  return 64.0 - kFocal * rho * std::sin(phi) / zc;
}
double projected_row(double rho, double h) {
  const double zc = rho * std::cos(kPitch) + (1.1 - h) * std::sin(kPitch);
  const double yc = rho * std::sin(kPitch) - (1.1 - h) * std::cos(kPitch);
  return 64.0 - kFocal * yc / zc;
}

TEST(FactoryEnv, RegisteredUnderItsName) {
  const auto env = make_env("factory");
  EXPECT_EQ(env->name(), "factory");
  EXPECT_EQ(env->attr_dim(), 10);
  const Observation obs = env->observe();
  EXPECT_EQ(obs.image.size(), size_t(128) * 128 * 3);
}

TEST(FactoryEnv, CloneStepsIndependently) {
  FactoryEnv env;
  env.reset(9);
  const auto copy = env.clone();
  const float act[2] = {1.0f, 1.0f};
  copy->step(act);
  EXPECT_NE(copy->state(), env.state());
  env.step(act);
  EXPECT_EQ(copy->state(), env.state());
}

TEST(FactoryGeometry, TableStraightAheadIsCentred) {
  // Facing the table square on (rotation = heading mod pi), the view is mirror-symmetric.
  const State cases[] = {
      make_state(0, 0, 0, 2.5f, 0, 0),
      make_state(1, -1, 2.0f, 1 + 2.5f * std::cos(2.0f), -1 + 2.5f * std::sin(2.0f), 2.0f),
      make_state(-0.5f, 0.5f, 4.0f, -0.5f + 2 * std::cos(4.0f), 0.5f + 2 * std::sin(4.0f),
                 4.0f - kPi + kPi / 2)};
  for (const State& s : cases) {
    const TableView v = view_table(s);
    EXPECT_GT(v.samples, 400);
    EXPECT_NEAR(v.column, 64.0, 0.3);
    // Between the rows of the table top's centre and of the floor below it.
    const double rho = std::hypot(s.table_x - s.robot_x, s.table_y - s.robot_y);
    EXPECT_GT(v.row, projected_row(rho, factory::kTableHeight));
    EXPECT_LT(v.row, projected_row(rho, 0.0));
  }
}

TEST(FactoryGeometry, TableBehindTheRobotIsAbsent) {
  const State s = make_state(0, 0, 0, -2.5f, 0, 0.4f);
  EXPECT_EQ(view_table(s).samples, 0);
  EXPECT_FALSE(factory::table_may_be_visible(s));
  const State side = make_state(0, 0, kPi / 2, 0, -2.0f, 0.4f);  // table on the right, behind
  EXPECT_EQ(view_table(side).samples, 0);
}

TEST(FactoryGeometry, TurningByPiOver16MovesTheTableByTheExpectedPixels) {
  // The table seen end on (narrow in the image) so that its centroid moves like its centre.
  const double rho = 3.5;
  const State ahead = make_state(0, 0, 0, float(rho), 0, 0);
  const TableView v0 = view_table(ahead);
  for (float sign : {1.0f, -1.0f}) {
    State turned = ahead;
    turned.robot_heading = sign * kPi / 16;
    if (turned.robot_heading < 0) turned.robot_heading += 2 * kPi;
    const TableView v1 = view_table(turned);
    const double expected = projected_column(rho, -sign * kPi / 16, factory::kTableHeight) -
                            projected_column(rho, 0, 0);
    ASSERT_GT(v1.samples, 0);
    EXPECT_GT(std::abs(expected), 20.0);
    EXPECT_NEAR(v1.column - v0.column, expected, 1.0) << "sign " << sign;
    // Turning left (counter-clockwise) moves the table to the right of the image.
    EXPECT_EQ(v1.column > v0.column, sign > 0);
  }
}

TEST(FactoryGeometry, TheFourWallsLookClearlyDifferent) {
  // From the centre, facing each wall; the table sits in a corner out of view.
  std::vector<std::vector<uint8_t>> views;
  for (int k = 0; k < 4; ++k) {
    const State s = make_state(0, 0, float(k) * kPi / 2, -3.0f, -3.0f, kPi / 4);
    EXPECT_EQ(view_table(s).samples, 0);
    views.push_back(render_state(s));
  }
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) {
      EXPECT_GT(mean_abs_diff(views[a], views[b]), 15.0) << a << " " << b;
      // Above the horizon (the upper 60 rows show the wall) the views differ far more.
      const std::vector<uint8_t> ua(views[a].begin(), views[a].begin() + 60 * 128 * 3);
      const std::vector<uint8_t> ub(views[b].begin(), views[b].begin() + 60 * 128 * 3);
      EXPECT_GT(mean_abs_diff(ua, ub), 25.0) << a << " " << b;  // measured 33 to 63
    }
}

TEST(FactoryDynamics, WallCollisionTerminatesWithPenalty) {
  FactoryEnv env;
  env.set_state(make_state(3.5f, 0, 0, -2.0f, 2.0f, 0));
  const float forward[2] = {1.0f, 0.0f};
  StepResult r;
  int steps = 0;
  do {
    r = env.step(forward);
    ++steps;
  } while (!r.terminated && steps < 20);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_FLOAT_EQ(r.reward, -10000.0f);
  EXPECT_EQ(steps, 5);  // 3.5 + 5 * 0.05 = 3.75 > 4 - 0.27
}

TEST(FactoryDynamics, PropCollisionTerminatesWithPenalty) {
  FactoryEnv env;  // the cabinet against the south wall spans x 1.8..2.8, y -4..-3.5
  env.set_state(make_state(2.3f, -3.0f, 3 * kPi / 2, -2.0f, 2.0f, 0));
  const float forward[2] = {1.0f, 0.0f};
  StepResult r;
  for (int i = 0; i < 5; ++i) {
    r = env.step(forward);
    EXPECT_EQ(r.terminated, i == 4) << i;  // y = -3.25 is still clear, -3.25 - eps is not
  }
  EXPECT_FLOAT_EQ(r.reward, -10000.0f);
}

TEST(FactoryDynamics, ReachingTheTableTerminatesWithTheStepReward) {
  FactoryEnv env;  // table footprint from x = 0.5; success once the gap is <= 0.27 + 0.15
  env.set_state(make_state(0, 0, 0, 1.1f, 0, 0));
  const float forward[2] = {1.0f, 0.0f};
  StepResult r = env.step(forward);
  EXPECT_FALSE(r.terminated);  // gap 0.45
  r = env.step(forward);
  EXPECT_TRUE(r.terminated);  // gap 0.40
  EXPECT_NEAR(r.reward, -1.0f, 1e-5);
}

TEST(FactoryDynamics, SuccessIsCheckedBeforeCollision) {
  FactoryEnv env;  // table near the east wall: the step that hits the wall also reaches it
  env.set_state(make_state(3.70f, 0.55f, 0, 3.1f, 0, 0));
  const float forward[2] = {1.0f, 0.0f};
  const StepResult r = env.step(forward);
  EXPECT_TRUE(factory::robot_collides(env.world_state().robot_x, env.world_state().robot_y));
  EXPECT_TRUE(r.terminated);
  EXPECT_NEAR(r.reward, FactoryEnv::reward(env.world_state()), 1e-5);
  EXPECT_GT(r.reward, -100.0f);
}

TEST(FactoryDynamics, RewardMatchesTheFormula) {
  FactoryEnv env;
  env.set_state(make_state(0, 0, 0, 3.0f, 4.0f, 0));
  const float still[2] = {0.0f, 0.0f};
  EXPECT_NEAR(env.step(still).reward, -5.0f - 10.0f * std::atan2(4.0f, 3.0f), 1e-4);
  // Independently: the angle is arccos of the cosine between heading and robot->table.
  Rng rng(5);
  for (int i = 0; i < 100; ++i) {
    const State s = make_state(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0, 2 * kPi),
                               rng.uniform(-3, 3), rng.uniform(-3, 3), 0);
    const double dx = s.table_x - s.robot_x, dy = s.table_y - s.robot_y, d = std::hypot(dx, dy);
    const double cosine = (std::cos(s.robot_heading) * dx + std::sin(s.robot_heading) * dy) / d;
    const double expected = -d - 10.0 * std::acos(std::clamp(cosine, -1.0, 1.0));
    EXPECT_NEAR(FactoryEnv::reward(s), expected, 2e-3);
  }
}

TEST(FactoryDynamics, ActionsRotateThenMoveAndAreClipped) {
  FactoryEnv env;
  env.set_state(make_state(0, 0, 0, -3.0f, -3.0f, 0));
  const float act[2] = {5.0f, 1.0f};  // clipped to (1, 1)
  env.step(act);
  const State& s = env.world_state();
  EXPECT_NEAR(s.robot_heading, kPi / 16, 1e-6);
  EXPECT_NEAR(s.robot_x, 0.05f * std::cos(kPi / 16), 1e-6);
  EXPECT_NEAR(s.robot_y, 0.05f * std::sin(kPi / 16), 1e-6);
  const float bad[1] = {0.0f};
  EXPECT_THROW(env.step(bad), std::invalid_argument);
  const float nan[2] = {std::nanf(""), 0.0f};
  EXPECT_THROW(env.step(nan), std::invalid_argument);
}

TEST(FactoryDynamics, TruncatedAfter300Steps) {
  FactoryEnv env;
  env.reset(3);
  const float still[2] = {0.0f, 0.0f};
  for (int i = 1; i <= 300; ++i) {
    const StepResult r = env.step(still);
    ASSERT_FALSE(r.terminated);
    EXPECT_EQ(r.truncated, i == 300) << i;
  }
}

TEST(FactoryDynamics, SameSeedSameEpisode) {
  FactoryEnv a, b, c;
  a.set_render(true);
  b.set_render(true);
  const Observation oa = a.reset(42), ob = b.reset(42), oc = c.reset(43);
  EXPECT_EQ(oa.attr, ob.attr);
  EXPECT_EQ(oa.image, ob.image);
  EXPECT_EQ(oa.image.size(), size_t(128) * 128 * 3);
  EXPECT_NE(oa.attr, oc.attr);
  Rng rng(1);
  for (int i = 0; i < 60; ++i) {
    const float act[2] = {rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const StepResult ra = a.step(act), rb = b.step(act);
    ASSERT_EQ(ra.obs.attr, rb.obs.attr);
    ASSERT_EQ(ra.obs.image, rb.obs.image);
    ASSERT_EQ(ra.reward, rb.reward);
    ASSERT_EQ(ra.terminated, rb.terminated);
    if (ra.terminated) break;
  }
  const auto copy = a.clone();
  EXPECT_EQ(copy->state(), a.state());
  EXPECT_EQ(copy->observe().image, a.observe().image);
}

TEST(FactoryDynamics, AGreedyPolicyReachesTheTable) {
  // Turn towards the table, drive once facing it: every episode ends in success.
  FactoryEnv env;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    env.reset(seed);
    StepResult r;
    int steps = 0;
    do {
      const State& s = env.world_state();
      const float d = std::remainder(
          std::atan2(s.table_y - s.robot_y, s.table_x - s.robot_x) - s.robot_heading, 2 * kPi);
      const float turn = std::clamp(d / FactoryEnv::kTurn, -1.0f, 1.0f);
      const float act[2] = {std::abs(d - turn * FactoryEnv::kTurn) < 0.05f ? 1.0f : 0.0f, turn};
      r = env.step(act);
      ++steps;
    } while (!r.terminated && !r.truncated);
    EXPECT_TRUE(r.terminated) << seed;
    EXPECT_GT(r.reward, -100.0f) << seed;  // success, not a collision
    EXPECT_LT(steps, 150) << seed;
  }
}

TEST(FactoryReset, FollowsTheResetDistribution) {
  FactoryEnv env;
  for (uint64_t seed = 0; seed < 300; ++seed) {
    env.reset(seed);
    const State& s = env.world_state();
    ASSERT_LE(std::abs(s.robot_x), 0.5f);
    ASSERT_LE(std::abs(s.robot_y), 0.5f);
    ASSERT_GE(s.robot_heading, 0.0f);
    ASSERT_LT(s.robot_heading, 2 * kPi);
    ASSERT_GE(std::hypot(s.table_x - s.robot_x, s.table_y - s.robot_y), 1.5f);
    ASSERT_TRUE(factory::table_placement_valid(s.table_x, s.table_y, s.table_rotation));
    ASSERT_GE(s.table_rotation, 0.0f);
    ASSERT_LT(s.table_rotation, kPi);
    ASSERT_GE(s.table_hue, 0.0f);
    ASSERT_LT(s.table_hue, 1.0f);
  }
}

TEST(FactoryGeometry, TablePlacementKeepsClearOfWallsAndProps) {
  EXPECT_TRUE(factory::table_placement_valid(0, 0, 0.3f));
  EXPECT_FALSE(factory::table_placement_valid(3.3f, 1.5f, 0));       // 0.1 m from the east wall
  EXPECT_TRUE(factory::table_placement_valid(3.0f, 1.5f, 0));        // 0.4 m
  EXPECT_FALSE(factory::table_placement_valid(3.2f, 1.5f, 0));       // 0.2 m
  EXPECT_TRUE(factory::table_placement_valid(3.2f, 1.5f, kPi / 2));  // turned: 0.45 m
  EXPECT_FALSE(factory::table_placement_valid(2.3f, -3.0f, 0));      // 0.15 m from the cabinet
  EXPECT_FALSE(factory::table_placement_valid(-2.5f, -1.8f, 0.2f));  // 0.04 m from the machine
}

TEST(FactoryAttributes, DecodeInvertsEncodeAndRendersTheSameScene) {
  Rng rng(11);
  for (int i = 0; i < 20; ++i) {
    const State s = FactoryEnv::sample_reset_state(rng);
    float attr[10];
    FactoryEnv::encode(s, attr);
    for (float a : attr) ASSERT_LE(std::abs(a), 1.0f);
    EXPECT_GE(attr[7], 0.0f);  // sin of a rotation in [0, pi)
    const State d = FactoryEnv::decode(attr);
    EXPECT_NEAR(d.robot_x, s.robot_x, 1e-5);
    EXPECT_NEAR(d.robot_y, s.robot_y, 1e-5);
    EXPECT_NEAR(std::cos(d.robot_heading - s.robot_heading), 1.0, 1e-6);
    EXPECT_NEAR(d.table_x, s.table_x, 1e-5);
    EXPECT_NEAR(d.table_y, s.table_y, 1e-5);
    EXPECT_NEAR(d.table_rotation, s.table_rotation, 1e-4);
    EXPECT_NEAR(std::cos(2 * kPi * (d.table_hue - s.table_hue)), 1.0, 1e-6);
    FactoryEnv env;
    std::vector<uint8_t> decoded(size_t(128) * 128 * 3);
    env.render_attributes(attr, decoded.data());
    EXPECT_LT(mean_abs_diff(decoded, render_state(s)), 0.05);
  }
  // A model's output with a negative sine is the same table turned by pi.
  float attr[10] = {0, 0, 1, 0, 0.5f, 0, std::cos(-0.5f), std::sin(-0.5f), 1, 0};
  EXPECT_NEAR(FactoryEnv::decode(attr).table_rotation, kPi - 0.5f, 1e-5);
  float short_attr[3] = {0, 0, 0};
  EXPECT_THROW(FactoryEnv::decode(short_attr), std::invalid_argument);
}

TEST(FactoryDataset, SamplesAlwaysShowTheTable) {
  FactoryEnv env;
  Rng rng(2);
  int partial = 0;
  for (int i = 0; i < 40; ++i) {
    float attr[10];
    std::vector<uint8_t> image(size_t(128) * 128 * 3);
    std::vector<float> st;
    env.sample_dataset_item(rng, attr, image.data(), &st);
    ASSERT_EQ(st.size(), 7u);
    const State s = make_state(st[0], st[1], st[2], st[3], st[4], st[5], st[6]);
    EXPECT_FALSE(factory::robot_collides(s.robot_x, s.robot_y));
    EXPECT_TRUE(factory::table_placement_valid(s.table_x, s.table_y, s.table_rotation));
    const TableView v = view_table(s);
    EXPECT_GT(v.samples, 0);
    partial += v.samples < 400;
    float expected[10];
    FactoryEnv::encode(s, expected);
    for (int k = 0; k < 10; ++k) EXPECT_FLOAT_EQ(attr[k], expected[k]);
    EXPECT_EQ(image, render_state(s));
    EXPECT_TRUE(env.object_visible(st));  // the visibility fact agrees with the sampler
  }
  EXPECT_GT(partial, 0);  // some views show only part of the table
}

TEST(FactoryDataset, ObjectVisibleReadsTheRawStateAndRefusesBadOnes) {
  FactoryEnv env;
  auto raw = [](const State& s) {
    return std::vector<float>{s.robot_x, s.robot_y,        s.robot_heading, s.table_x,
                              s.table_y, s.table_rotation, s.table_hue};
  };
  EXPECT_TRUE(env.object_visible(raw(make_state(0, 0, 0, 2.5f, 0, 0))));
  EXPECT_FALSE(env.object_visible(raw(make_state(0, 0, 0, -2.5f, 0, 0.4f))));  // behind
  EXPECT_EQ(FactoryEnv::from_raw_state(raw(make_state(1, 2, 3, -1, -2, 0.5f, 0.25f))).table_hue,
            0.25f);
  EXPECT_THROW(env.object_visible(std::vector<float>(6, 0.0f)), std::invalid_argument);
  std::vector<float> nan_state = raw(make_state(0, 0, 0, 2.5f, 0, 0));
  nan_state[3] = std::nanf("");
  EXPECT_THROW(env.object_visible(nan_state), std::invalid_argument);
}

// The coverage map is the object buffer averaged per output pixel: its sum is the table's
// samples / 4, its centroid the table's, its non-zero pixels what render() counts; empty
// for a table behind the robot. The renderer's own pixel images never read it.
TEST(FactoryDataset, ObjectCoverageIsTheTablesShareOfEachPixel) {
  FactoryEnv env;
  auto raw = [](const State& s) {
    return std::vector<float>{s.robot_x, s.robot_y,        s.robot_heading, s.table_x,
                              s.table_y, s.table_rotation, s.table_hue};
  };
  const int n = factory::kImageSize;
  for (const State& s : {make_state(0, 0, 0, 2.5f, 0, 0), make_state(1, -1, 2.0f, 0.2f, 0.5f, 1.0f),
                         make_state(-1, 1, 0.3f, 1.5f, 1.8f, 0.7f)}) {
    std::vector<float> cov(size_t(n) * n, -1.0f);
    ASSERT_TRUE(env.object_coverage(raw(s), cov.data()));
    const TableView v = view_table(s);
    double sum = 0, row = 0, col = 0;
    int pixels = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const float c = cov[size_t(y) * n + x];
        EXPECT_GE(c, 0.0f);
        EXPECT_LE(c, 1.0f);
        sum += c, row += c * (y + 0.5), col += c * (x + 0.5), pixels += c > 0;
      }
    EXPECT_DOUBLE_EQ(sum, v.samples / 4.0);
    if (v.samples > 0) {
      EXPECT_NEAR(row / sum, v.row, 0.5);
      EXPECT_NEAR(col / sum, v.column, 0.5);
    }
    RasterRenderer renderer(n, 2);
    EXPECT_EQ(pixels, factory::render(s, renderer, nullptr));
  }
  std::vector<float> cov(size_t(n) * n, -1.0f);
  ASSERT_TRUE(env.object_coverage(raw(make_state(0, 0, 0, -2.5f, 0, 0.4f)), cov.data()));
  EXPECT_EQ(*std::max_element(cov.begin(), cov.end()), 0.0f);
  EXPECT_EQ(*std::min_element(cov.begin(), cov.end()), 0.0f);
}

}  // namespace
}  // namespace gwrl::envs
