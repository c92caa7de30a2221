// Aligned allocation with a bounded recycling cache for large blocks. The cache evicts the
// least recently parked block: a long-lived process (the experiment runner) would otherwise
// keep the block sizes of finished stages and thrash the current stage's largest buffers.
#include "nn/memory.h"

#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <list>
#include <map>
#include <mutex>

namespace gwrl::nn {
namespace {

constexpr size_t kAlign = 64;
constexpr size_t kMinCached = size_t{256} << 10;  // smaller blocks: plain malloc is fast

struct Parked {
  size_t size;
  void* block;
};

struct Cache {
  std::mutex mutex;
  std::list<Parked> order;                                     // oldest parked first
  std::multimap<size_t, std::list<Parked>::iterator> by_size;  // rounded size -> entry
  size_t bytes = 0;
  size_t limit = size_t{1} << 30;  // at most 1 GiB parked by default
  std::atomic<uint64_t> fresh{0};  // cacheable blocks that had to come from malloc

  void erase(std::multimap<size_t, std::list<Parked>::iterator>::iterator it) {
    bytes -= it->first;
    order.erase(it->second);
    by_size.erase(it);
  }
  void evict_oldest() {
    const Parked oldest = order.front();
    auto [lo, hi] = by_size.equal_range(oldest.size);
    for (auto it = lo; it != hi; ++it)
      if (it->second == order.begin()) {
        erase(it);
        break;
      }
    std::free(oldest.block);
  }
};

Cache& cache() {
  static Cache* c = new Cache();  // never destroyed: tensors may be freed during exit
  return *c;
}

// Eigen's GEMM allocates its packing buffers on every product; keep glibc from serving
// those (and other mid-sized blocks) with fresh mmaps that page-fault on each use.
const bool g_malloc_tuned = [] {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  return true;
}();

size_t rounded(size_t bytes) { return (bytes + 4095) & ~size_t{4095}; }

void* raw_allocate(size_t bytes) {
  void* p = std::aligned_alloc(kAlign, (bytes + kAlign - 1) & ~(kAlign - 1));
  if (!p) throw std::bad_alloc();
  return p;
}

}  // namespace

void* storage_allocate(size_t bytes) {
  if (bytes == 0) return nullptr;
  if (bytes < kMinCached) return raw_allocate(bytes);
  const size_t size = rounded(bytes);
  Cache& c = cache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    auto it = c.by_size.find(size);
    if (it != c.by_size.end()) {
      void* p = it->second->block;
      c.erase(it);
      return p;
    }
  }
  c.fresh.fetch_add(1, std::memory_order_relaxed);
  return raw_allocate(size);
}

void storage_deallocate(void* p, size_t bytes) {
  if (!p) return;
  if (bytes < kMinCached) {
    std::free(p);
    return;
  }
  const size_t size = rounded(bytes);
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  if (size > c.limit) {
    std::free(p);
    return;
  }
  while (c.bytes + size > c.limit) c.evict_oldest();
  c.order.push_back({size, p});
  c.by_size.emplace(size, std::prev(c.order.end()));
  c.bytes += size;
}

size_t storage_cached_bytes() {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.bytes;
}

void storage_release_cache() {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  for (const Parked& b : c.order) std::free(b.block);
  c.order.clear();
  c.by_size.clear();
  c.bytes = 0;
}

void set_storage_cache_limit(size_t bytes) {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.limit = bytes;
  while (c.bytes > c.limit) c.evict_oldest();
}

size_t storage_cache_limit() {
  Cache& c = cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.limit;
}

uint64_t storage_fresh_allocations() { return cache().fresh.load(std::memory_order_relaxed); }

}  // namespace gwrl::nn
