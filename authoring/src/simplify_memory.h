// simplify_memory.h — internal to the authoring library: allocation hints for the large
// working arrays of the hierarchy builder and of compute_bounds.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace semisimp::detail {

// Large working arrays are read at random (a collapse touches nodes anywhere on the mesh),
// so on big meshes TLB misses cost as much as cache misses. Backing them with transparent
// huge pages, where the kernel leaves that to madvise, removes most of them; the advice is
// given before first touch so the pages are huge from the start. Only a hint: results do
// not depend on it.
inline void advise_huge(const void* p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  if (bytes < 2 * kHuge) return;
  uintptr_t lo = (uintptr_t(p) + kHuge - 1) & ~(kHuge - 1);
  uintptr_t hi = (uintptr_t(p) + bytes) & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
  (void)p, (void)bytes;
#endif
}

template <class T>
void reserve_huge(std::vector<T>& v, size_t n) {
  if (v.capacity() >= n) return;
  v.reserve(n);
  advise_huge(v.data(), v.capacity() * sizeof(T));
}

// v = n copies of x, in freshly advised memory.
template <class T>
void assign_huge(std::vector<T>& v, size_t n, const std::type_identity_t<T>& x) {
  if (v.capacity() < n) {
    std::vector<T>().swap(v);
    reserve_huge(v, n);
  }
  v.assign(n, x);
}

// v keeps its first `keep` elements and grows to n, into freshly advised memory.
template <class T>
void grow_huge(std::vector<T>& v, size_t keep, size_t n) {
  std::vector<T> bigger;
  reserve_huge(bigger, n);
  bigger.assign(v.begin(), v.begin() + std::min(keep, v.size()));
  bigger.resize(n);
  v.swap(bigger);
}

}  // namespace semisimp::detail
