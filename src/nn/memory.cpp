// Aligned allocation with a bounded recycling cache for large blocks.
#include "nn/memory.h"

#include <malloc.h>

#include <cstdlib>
#include <map>
#include <mutex>

namespace gwrl::nn {
namespace {

constexpr size_t kAlign = 64;
constexpr size_t kMinCached = size_t{256} << 10;  // smaller blocks: plain malloc is fast
constexpr size_t kMaxCache = size_t{1} << 30;     // at most 1 GiB parked

struct Cache {
  std::mutex mutex;
  std::multimap<size_t, void*> blocks;  // rounded size -> block
  size_t bytes = 0;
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
    auto it = c.blocks.find(size);
    if (it != c.blocks.end()) {
      void* p = it->second;
      c.blocks.erase(it);
      c.bytes -= size;
      return p;
    }
  }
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
  // Make room by dropping the largest parked blocks first.
  while (c.bytes + size > kMaxCache && !c.blocks.empty()) {
    auto last = std::prev(c.blocks.end());
    std::free(last->second);
    c.bytes -= last->first;
    c.blocks.erase(last);
  }
  if (size > kMaxCache) {
    std::free(p);
    return;
  }
  c.blocks.emplace(size, p);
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
  for (auto& [size, p] : c.blocks) std::free(p);
  c.blocks.clear();
  c.bytes = 0;
}

}  // namespace gwrl::nn
