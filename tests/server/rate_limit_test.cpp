// The latent routes' token bucket, on a fake clock: a burst, then the steady rate.
#include "server/rate_limit.h"

#include <gtest/gtest.h>

namespace gwrl::server {
namespace {

TEST(RateLimit, BurstThenSteadyRate) {
  RateLimit limit(10, 3);  // 10 a second, 3 at once
  const auto t0 = RateLimit::Clock::now();
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(limit.take(t0)) << i;
  EXPECT_FALSE(limit.take(t0));
  EXPECT_FALSE(limit.take(t0 + std::chrono::milliseconds(50)));  // half a token back
  EXPECT_TRUE(limit.take(t0 + std::chrono::milliseconds(100)));
  EXPECT_FALSE(limit.take(t0 + std::chrono::milliseconds(100)));
  // A long pause refills only up to the burst.
  const auto later = t0 + std::chrono::seconds(60);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(limit.take(later)) << i;
  EXPECT_FALSE(limit.take(later));
}

}  // namespace
}  // namespace gwrl::server
