// Storage allocation for tensors: 64-byte aligned, not zero-filled unless asked, and large
// blocks are recycled through a size-keyed cache of the thread that freed them (a request
// gets a parked block of its size or up to a quarter larger). Training allocates the same
// tensor sizes every step, an evaluation slightly smaller ones as its episodes end;
// recycling avoids the page faults and kernel zeroing of fresh mmap'd memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>
#include <vector>

namespace gwrl::nn {

void* storage_allocate(size_t bytes);
void storage_deallocate(void* p, size_t bytes);
// Bytes currently parked in the recycling caches (every thread's).
size_t storage_cached_bytes();
// Frees every block the calling thread's cache parks.
void storage_release_cache();
// Most bytes the caches park together (default 1 GiB); lowering it evicts the calling
// thread's oldest blocks (the others' go as their threads free more).
void set_storage_cache_limit(size_t bytes);
size_t storage_cache_limit();
// Blocks of a cacheable size (>= 256 KiB) that the cache could not serve, since start.
uint64_t storage_fresh_allocations();

// std::allocator-compatible: default construction leaves floats uninitialised, so
// Storage(n) is cheap and Storage(n, v) fills.
template <class T>
struct TensorAllocator {
  using value_type = T;
  TensorAllocator() noexcept = default;
  template <class U>
  TensorAllocator(const TensorAllocator<U>&) noexcept {}
  T* allocate(size_t n) { return static_cast<T*>(storage_allocate(n * sizeof(T))); }
  void deallocate(T* p, size_t n) noexcept { storage_deallocate(p, n * sizeof(T)); }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const TensorAllocator<U>&) const noexcept {
    return true;
  }
};

using Storage = std::vector<float, TensorAllocator<float>>;

}  // namespace gwrl::nn
