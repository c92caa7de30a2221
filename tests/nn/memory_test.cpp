// The storage recycling cache (nn/memory.h): blocks are reused by size (or a little larger), the
// cache stays under its limit, and it evicts the least recently parked block, so a stage's working
// set survives beside stale blocks left by earlier stages of the same process.
#include "nn/memory.h"

#include <gtest/gtest.h>

#include <cstring>
#include <thread>
#include <vector>

namespace gwrl::nn {
namespace {

constexpr size_t kMiB = size_t{1} << 20;

class StorageCache : public ::testing::Test {
 protected:
  void SetUp() override {
    saved_limit_ = storage_cache_limit();
    storage_release_cache();
  }
  void TearDown() override {
    storage_release_cache();
    set_storage_cache_limit(saved_limit_);
  }
  size_t saved_limit_ = 0;
};

// Allocates and frees one block of each size, as a training step does with its buffers.
void run_step(const std::vector<size_t>& sizes) {
  std::vector<void*> blocks;
  for (size_t s : sizes) blocks.push_back(storage_allocate(s));
  for (size_t i = 0; i < sizes.size(); ++i) storage_deallocate(blocks[i], sizes[i]);
}

TEST_F(StorageCache, ReusesAFreedBlockOfTheSameSize) {
  void* a = storage_allocate(2 * kMiB);
  storage_deallocate(a, 2 * kMiB);
  EXPECT_EQ(storage_cached_bytes(), 2 * kMiB);
  const uint64_t fresh = storage_fresh_allocations();
  void* b = storage_allocate(2 * kMiB);
  EXPECT_EQ(b, a);
  EXPECT_EQ(storage_fresh_allocations(), fresh);
  EXPECT_EQ(storage_cached_bytes(), 0u);
  storage_deallocate(b, 2 * kMiB);
}

// An evaluation's batch shrinks as its episodes end: a request up to a quarter smaller than
// a parked block gets that block (which goes back at its own size); a much smaller one
// leaves it for the sizes it fits.
TEST_F(StorageCache, ASlightlySmallerRequestReusesALargerBlock) {
  void* a = storage_allocate(4 * kMiB);
  storage_deallocate(a, 4 * kMiB);
  const size_t smaller = 4 * kMiB - 700 * 1024;
  void* b = storage_allocate(smaller);
  EXPECT_EQ(b, a);
  EXPECT_EQ(storage_cached_bytes(), 0u);
  std::memset(b, 1, smaller);
  storage_deallocate(b, smaller);
  EXPECT_EQ(storage_cached_bytes(), 4 * kMiB);
  const uint64_t fresh = storage_fresh_allocations();
  void* c = storage_allocate(2 * kMiB);
  EXPECT_NE(c, a);
  EXPECT_EQ(storage_fresh_allocations(), fresh + 1);
  EXPECT_EQ(storage_cached_bytes(), 4 * kMiB);
  storage_deallocate(c, 2 * kMiB);
}

TEST_F(StorageCache, StaysUnderItsLimit) {
  set_storage_cache_limit(5 * kMiB);
  run_step({kMiB, 2 * kMiB, 3 * kMiB, 4 * kMiB});
  EXPECT_LE(storage_cached_bytes(), 5 * kMiB);
  set_storage_cache_limit(2 * kMiB);
  EXPECT_LE(storage_cached_bytes(), 2 * kMiB);
  void* big = storage_allocate(3 * kMiB);  // larger than the whole cache: not parked
  storage_deallocate(big, 3 * kMiB);
  EXPECT_LE(storage_cached_bytes(), 2 * kMiB);
}

TEST_F(StorageCache, StaleBlocksGoBeforeTheWorkingSet) {
  set_storage_cache_limit(8 * kMiB);
  // An earlier stage leaves three 1 MiB blocks of sizes the current one never asks for.
  run_step({kMiB, kMiB + 4096, kMiB + 8192});
  ASSERT_EQ(storage_cached_bytes(), 3 * kMiB + 12288);
  // The current stage's two 3 MiB buffers fit only once the stale blocks are gone; evicting
  // the largest parked block first (the old policy) dropped one of them every step instead.
  const std::vector<size_t> working_set = {3 * kMiB, 3 * kMiB + 4096};
  run_step(working_set);
  const uint64_t fresh = storage_fresh_allocations();
  for (int step = 0; step < 10; ++step) run_step(working_set);
  EXPECT_EQ(storage_fresh_allocations(), fresh);
}

// A freed block goes back to its thread: another thread asking for the size gets a fresh
// one, and a thread's parked blocks are freed when it ends.
TEST_F(StorageCache, EachThreadReusesItsOwnBlocks) {
  void* a = storage_allocate(2 * kMiB);
  storage_deallocate(a, 2 * kMiB);
  ASSERT_EQ(storage_cached_bytes(), 2 * kMiB);
  std::thread other([&] {
    const uint64_t fresh = storage_fresh_allocations();
    void* b = storage_allocate(2 * kMiB);
    EXPECT_NE(b, a);
    EXPECT_EQ(storage_fresh_allocations(), fresh + 1);
    storage_deallocate(b, 2 * kMiB);
    EXPECT_EQ(storage_cached_bytes(), 4 * kMiB);
    void* again = storage_allocate(2 * kMiB);  // its own block, newest first
    EXPECT_EQ(again, b);
    storage_deallocate(again, 2 * kMiB);
  });
  other.join();
  EXPECT_EQ(storage_cached_bytes(), 2 * kMiB);  // the other thread's block went with it
  EXPECT_EQ(storage_allocate(2 * kMiB), a);
  storage_deallocate(a, 2 * kMiB);
}

}  // namespace
}  // namespace gwrl::nn
