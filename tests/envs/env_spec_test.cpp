// Every environment's spec agrees with the environment it describes (attributes, image,
// actions, time limit), unknown names are refused by name, and actions read as labels.
#include "envs/env_spec.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "envs/env.h"

using namespace gwrl::envs;

TEST(EnvSpec, AgreesWithTheEnvironment) {
  ASSERT_EQ(env_specs().size(), env_names().size());
  for (const auto& spec : env_specs()) {
    SCOPED_TRACE(spec.name);
    const auto env = make_env(spec.name);
    EXPECT_EQ(env->name(), spec.name);
    EXPECT_EQ(&env->spec(), &spec);
    EXPECT_EQ(&env_spec(spec.id), &spec);
    EXPECT_EQ(env->attr_dim(), spec.attr_dim());
    EXPECT_EQ(env->image_size(), spec.image_size);
    EXPECT_EQ(env->max_steps(), spec.max_steps);
    EXPECT_EQ(env->action_space().discrete, spec.discrete_actions);
    EXPECT_EQ(env->action_space().n, int(spec.action_labels.size()));
    EXPECT_GT(spec.low_paired_fraction, 0);
    EXPECT_LT(spec.low_paired_fraction, 1);
    // The class block is one-hot: a sampled item has exactly one 1 in it.
    gwrl::Rng rng(3);
    std::vector<float> attr(size_t(spec.attr_dim()));
    std::vector<uint8_t> image(size_t(spec.image_size) * spec.image_size * 3);
    env->sample_dataset_item(rng, attr.data(), image.data(), nullptr);
    float ones = 0;
    for (int i = 0; i < spec.attr_classes; ++i) ones += attr[size_t(i)];
    EXPECT_EQ(ones, spec.attr_classes > 0 ? 1.0f : 0.0f);
    // It maps its object's pixels exactly when its spec says so.
    std::vector<float> state;
    env->sample_dataset_item(rng, attr.data(), image.data(), &state);
    std::vector<float> coverage(size_t(spec.image_size) * spec.image_size, -1.0f);
    EXPECT_EQ(env->object_coverage(state, coverage.data()), spec.maps_object_pixels);
    // It draws items without its object exactly when its spec says the object can leave
    // the view, and those items do not show it.
    EXPECT_TRUE(env->object_visible(state));
    if (spec.object_can_leave_view) {
      env->sample_hidden_object_item(rng, attr.data(), image.data(), &state);
      EXPECT_FALSE(env->object_visible(state));
      if (spec.maps_object_pixels) {  // and its map of the object is empty
        std::fill(coverage.begin(), coverage.end(), -1.0f);
        ASSERT_TRUE(env->object_coverage(state, coverage.data()));
        EXPECT_EQ(*std::max_element(coverage.begin(), coverage.end()), 0.0f);
        EXPECT_EQ(*std::min_element(coverage.begin(), coverage.end()), 0.0f);
      }
    } else {
      EXPECT_THROW(env->sample_hidden_object_item(rng, attr.data(), image.data(), &state),
                   std::logic_error);
    }
  }
}

TEST(EnvSpec, PaperFacts) {
  EXPECT_EQ(env_spec("simple-shapes").low_paired_fraction, 0.01);
  EXPECT_EQ(env_spec("factory").low_paired_fraction, 0.25);
  EXPECT_EQ(env_spec("simple-shapes").attr_classes, 3);
  EXPECT_EQ(env_spec("factory").attr_continuous(), 10);
}

TEST(EnvSpec, UnknownNameListsTheKnownOnes) {
  try {
    env_spec("shapes");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown environment 'shapes' (known: simple-shapes, factory)");
  }
}

TEST(EnvSpec, ActionLabels) {
  const std::vector<float> up = {2};
  EXPECT_EQ(env_spec("simple-shapes").action_label(up), "y+1");
  const std::vector<float> drive = {0.5f, -0.25f};
  EXPECT_EQ(env_spec("factory").action_label(drive), "forward 0.50, turn -0.25");
  EXPECT_EQ(env_spec("factory").action_label({}), "");
}
