#pragma once
// Column: a per-particle column of floats (ParticleSet's, and a model's scratch of one value a particle),
// a std::vector whose allocator staggers large blocks within their 4 KiB page.
//
// glibc maps every large block afresh, each at the same offset into its first page, so columns of one
// length would all start at one address modulo 4 KiB. A pair pass reads and writes 10 to 15 of them at one
// index at a time: at one address modulo 4 KiB, their lines share one set of the L1 cache, more of them
// than it has ways, and the stores alias the loads. Each large block here starts a few cache lines further
// into its page than the one before it, cycling through 63 offsets (measured in a fresh process with
// AVX-512: the passes 1.03 to 1.32x faster; docs/benchmarks.md, "Where the columns lie in memory").
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace forcelab {

template <class T>
struct StaggeredAllocator {
  using value_type = T;
  // Blocks from this size on are staggered; smaller ones come from operator new, cache-line aligned.
  static constexpr std::size_t kLarge = std::size_t(1) << 16, kPage = 4096, kLine = 64;

  StaggeredAllocator() = default;
  template <class U>
  StaggeredAllocator(const StaggeredAllocator<U>&) {}  // NOLINT: rebinding is implicit

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kLarge) return static_cast<T*>(::operator new(bytes, std::align_val_t(kLine)));
    // Lines 1 to 63 of the page, 5 lines on each time (5 and 63 are coprime): the page's start, which
    // deallocate finds by rounding down, is never the block's.
    static std::atomic<std::uint32_t> count{0};
    const std::size_t line = 1 + count.fetch_add(1, std::memory_order_relaxed) * 5 % 63;
    auto* page = static_cast<std::byte*>(::operator new(bytes + kPage, std::align_val_t(kPage)));
    return reinterpret_cast<T*>(page + line * kLine);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < kLarge) return ::operator delete(p, std::align_val_t(kLine));
    const auto page = reinterpret_cast<std::uintptr_t>(p) & ~std::uintptr_t(kPage - 1);
    ::operator delete(reinterpret_cast<void*>(page), std::align_val_t(kPage));
  }
  friend bool operator==(const StaggeredAllocator&, const StaggeredAllocator&) { return true; }
};

using Column = std::vector<float, StaggeredAllocator<float>>;

}  // namespace forcelab
