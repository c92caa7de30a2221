#include "util/rng.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace gwrl {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const uint64_t va = a.next_u64();
    EXPECT_EQ(va, b.next_u64());
    EXPECT_NE(va, c.next_u64());
  }
}

TEST(Rng, UniformAndRandintStayInRange) {
  Rng r(1);
  int64_t lo_seen = 100, hi_seen = -100;
  for (int i = 0; i < 20000; ++i) {
    const float u = r.uniform();
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    const int64_t k = r.randint(7, 24);
    lo_seen = std::min(lo_seen, k);
    hi_seen = std::max(hi_seen, k);
  }
  EXPECT_EQ(lo_seen, 7);
  EXPECT_EQ(hi_seen, 24);
}

TEST(Rng, NormalMoments) {
  Rng r(7);
  double sum = 0, sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double v = r.normal();
    sum += v;
    sq += v * v;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.02);
}

TEST(Rng, PermutationIsAPermutation) {
  Rng r(3);
  auto p = r.permutation(50);
  std::sort(p.begin(), p.end());
  for (int i = 0; i < 50; ++i) EXPECT_EQ(p[i], i);
}

TEST(Rng, SplitStreamsDiffer) {
  Rng r(5);
  Rng a = r.split(0), b = r.split(1), a2 = r.split(0);
  EXPECT_NE(a.next_u64(), b.next_u64());
  EXPECT_EQ(r.split(0).next_u64(), a2.next_u64());
}

}  // namespace gwrl
