// The view cache: a view is made again exactly when its stamp changes (or, for a clocked
// one, the second turns), and kept otherwise.
#include "server/view_cache.h"

#include <gtest/gtest.h>

namespace gwrl::server::testing {
namespace {

TEST(ViewCache, KeepsAViewUntilItsStampChanges) {
  ViewCache cache;
  int made = 0;
  auto make = [&made] { return nlohmann::json{{"made", ++made}}; };
  EXPECT_EQ(cache.get("experiment/1", "v7", false, make)["made"], 1);
  EXPECT_EQ(cache.get("experiment/1", "v7", false, make)["made"], 1);
  EXPECT_EQ(cache.get("experiment/2", "v7", false, make)["made"], 2);  // its own key
  EXPECT_EQ(cache.get("experiment/1", "v8", false, make)["made"], 3);  // the store moved
  EXPECT_EQ(cache.get("experiment/1", "v8", false, make)["made"], 3);
  EXPECT_EQ(cache.get("experiment/1", "v7", false, make)["made"], 4);  // only the last is kept
  EXPECT_EQ(made, 4);
  EXPECT_EQ(cache.size(), 2u);
}

TEST(ViewCache, AClockedViewIsMadeAgainOnceTheSecondTurns) {
  ViewCache cache;
  int made = 0;
  auto make = [&made] { return nlohmann::json(++made); };
  const int first = cache.get("stages/1", "v1", true, make).get<int>();
  // Within a second the view is kept; asked for over more than a second, it is made again.
  int last = first;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(2500);
  while (std::chrono::steady_clock::now() < until) last = cache.get("stages/1", "v1", true, make);
  EXPECT_GE(last, first + 1);
  EXPECT_LE(last, first + 3);  // once per second turned, not per call
}

}  // namespace
}  // namespace gwrl::server::testing
