// Aligned allocation with a bounded recycling cache for large blocks, one per thread: a
// block comes back to the thread that freed it, the most recently parked first, so it is
// still in that core's cache. Shared, two stages training side by side in one process traded
// their buffers across cores and each stepped about 40% slower than in its own process
// (docs/benchmarks.md). The caches share one byte limit; each evicts its least recently
// parked block: a long-lived process (the experiment runner) would otherwise keep the block
// sizes of finished stages and thrash the current stage's largest buffers.
#include "nn/memory.h"

#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <list>
#include <map>

namespace gwrl::nn {
namespace {

constexpr size_t kAlign = 64;
constexpr size_t kMinCached = size_t{256} << 10;  // smaller blocks: plain malloc is fast

struct Parked {
  size_t size;
  void* block;
};

std::atomic<size_t> g_bytes{0};                // parked in every thread's cache
std::atomic<size_t> g_limit{size_t{1} << 30};  // at most 1 GiB parked by default
std::atomic<uint64_t> g_fresh{0};              // cacheable blocks that had to come from malloc

// Eigen's GEMM allocates its packing buffers on every product; keep glibc from serving
// those (and other mid-sized blocks) with fresh mmaps that page-fault on each use.
const bool g_malloc_tuned = [] {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  return true;
}();

class ThreadCache {
 public:
  ~ThreadCache();
  // The newest parked block of the smallest size in [size, size * 5/4], with that size;
  // {nullptr, 0} if none. A batch a little smaller than the last (an evaluation whose
  // episodes end one by one) reuses its blocks instead of faulting in fresh pages.
  std::pair<void*, size_t> take(size_t size) {
    auto lo = by_size_.lower_bound(size);
    if (lo == by_size_.end() || lo->first > size + size / 4) return {nullptr, 0};
    const size_t found = lo->first;
    auto newest = std::prev(by_size_.upper_bound(found));  // equal keys keep their order
    void* p = newest->second->block;
    erase(newest);
    return {p, found};
  }
  // Parks `p` unless even an empty cache of this thread could not make room under the limit.
  bool park(void* p, size_t size) {
    while (g_bytes.load(std::memory_order_relaxed) + size > g_limit.load(std::memory_order_relaxed))
      if (!evict_oldest()) return false;
    order_.push_back({size, p});
    by_size_.emplace(size, std::prev(order_.end()));
    g_bytes.fetch_add(size, std::memory_order_relaxed);
    return true;
  }
  void shrink_to(size_t limit) {
    while (g_bytes.load(std::memory_order_relaxed) > limit)
      if (!evict_oldest()) return;
  }
  void release() {
    while (evict_oldest()) {
    }
  }

 private:
  void erase(std::multimap<size_t, std::list<Parked>::iterator>::iterator it) {
    g_bytes.fetch_sub(it->first, std::memory_order_relaxed);
    order_.erase(it->second);
    by_size_.erase(it);
  }
  bool evict_oldest() {
    if (order_.empty()) return false;
    const Parked oldest = order_.front();
    auto [lo, hi] = by_size_.equal_range(oldest.size);
    for (auto it = lo; it != hi; ++it)
      if (it->second == order_.begin()) {
        erase(it);
        break;
      }
    std::free(oldest.block);
    return true;
  }

  std::list<Parked> order_;                                     // oldest parked first
  std::multimap<size_t, std::list<Parked>::iterator> by_size_;  // rounded size -> entry
};

// Trivially destructible, so still readable while the thread's other objects are destroyed:
// blocks freed after the cache is gone go straight to free().
thread_local bool t_cache_gone = false;

ThreadCache::~ThreadCache() {
  release();
  t_cache_gone = true;
}

ThreadCache* cache() {
  if (t_cache_gone) return nullptr;
  thread_local ThreadCache c;
  return &c;
}

size_t rounded(size_t bytes) { return (bytes + 4095) & ~size_t{4095}; }

void* raw_allocate(size_t bytes) {
  void* p = std::aligned_alloc(kAlign, (bytes + kAlign - 1) & ~(kAlign - 1));
  if (!p) throw std::bad_alloc();
  return p;
}

// A cacheable block carries its capacity in a header of kAlign bytes before the storage,
// since the cache may hand out a larger block than asked for and the caller frees with
// the size it asked for.
void* with_header(void* block, size_t capacity) {
  *static_cast<size_t*>(block) = capacity;
  return static_cast<char*>(block) + kAlign;
}

}  // namespace

void* storage_allocate(size_t bytes) {
  if (bytes == 0) return nullptr;
  if (bytes < kMinCached) return raw_allocate(bytes);
  const size_t size = rounded(bytes);
  if (ThreadCache* c = cache())
    if (auto [block, capacity] = c->take(size); block) return with_header(block, capacity);
  g_fresh.fetch_add(1, std::memory_order_relaxed);
  return with_header(raw_allocate(size + kAlign), size);
}

void storage_deallocate(void* p, size_t bytes) {
  if (!p) return;
  if (bytes < kMinCached) {
    std::free(p);
    return;
  }
  void* block = static_cast<char*>(p) - kAlign;
  const size_t capacity = *static_cast<const size_t*>(block);
  ThreadCache* c = cache();
  if (!c || capacity > g_limit.load(std::memory_order_relaxed) || !c->park(block, capacity))
    std::free(block);
}

size_t storage_cached_bytes() { return g_bytes.load(std::memory_order_relaxed); }

void storage_release_cache() {
  if (ThreadCache* c = cache()) c->release();
}

void set_storage_cache_limit(size_t bytes) {
  g_limit.store(bytes, std::memory_order_relaxed);
  if (ThreadCache* c = cache()) c->shrink_to(bytes);
}

size_t storage_cache_limit() { return g_limit.load(std::memory_order_relaxed); }

uint64_t storage_fresh_allocations() { return g_fresh.load(std::memory_order_relaxed); }

}  // namespace gwrl::nn
