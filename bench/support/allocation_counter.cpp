// Peak-memory accounting for the benchmarks: the global operator new/delete family is
// replaced (for the whole executable, shared libraries included, since the executable's
// definitions win symbol resolution) by malloc wrappers that count the bytes requested.
// OpenMesh and our library allocate through new; meshoptimizer takes its allocator from
// meshopt_setAllocator, which is pointed here too. Not seen: direct malloc calls (Embree's
// and TBB's own allocators, C code), which none of the measured simplifiers uses for its
// working set.
//
// Requested sizes, kept in a 16-byte header before each block, rather than
// malloc_usable_size(): glibc rounds large blocks to pages and moves its mmap threshold
// with the history of the heap, so usable sizes would differ from run to run.
//
// Counts are kept per thread: a block is charged to the thread that allocates or frees it.
// Other threads (TBB workers winding down after a parallel measure, the benchmark
// library) would otherwise add noise to a peak; the measured methods all run on the
// calling thread when TBB is capped at one thread, which is how peaks are taken.
#include <time.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <new>

#include <meshoptimizer.h>

#include "bench_support.h"

namespace semisimp::bench {
namespace {

// Plain integers: constant-initialised thread_locals cost one TLS access, no guard.
thread_local int64_t t_current = 0;
thread_local int64_t t_peak = 0;

/// Before every block: what was asked for and where malloc's block starts.
struct alignas(16) Header {
  size_t size;
  void* block;
};
static_assert(sizeof(Header) == 16);

void* counted_aligned(size_t size, size_t alignment) {
  if (alignment < alignof(Header)) alignment = alignof(Header);
  // The header sits just below the returned pointer, which stays `alignment`-aligned.
  const size_t offset = alignment >= sizeof(Header) ? alignment : sizeof(Header);
  void* block = nullptr;
  if (alignment == alignof(Header)) {
    block = std::malloc(size + offset);
  } else if (posix_memalign(&block, alignment, size + offset) != 0) {
    block = nullptr;
  }
  if (!block) return nullptr;
  char* p = static_cast<char*>(block) + offset;
  reinterpret_cast<Header*>(p)[-1] = Header{size, block};
  t_current += int64_t(size);
  if (t_current > t_peak) t_peak = t_current;
  return p;
}

void* counted_malloc(size_t size) { return counted_aligned(size, alignof(Header)); }

void counted_free(void* p) {
  if (!p) return;
  const Header h = reinterpret_cast<Header*>(p)[-1];
  t_current -= int64_t(h.size);
  std::free(h.block);
}

void* throwing(void* p) {
  if (!p) throw std::bad_alloc();
  return p;
}

}  // namespace

int64_t allocated_bytes() { return t_current; }
void reset_peak() { t_peak = t_current; }
int64_t peak_allocated_bytes() { return t_peak; }

void install_allocation_counting() { meshopt_setAllocator(counted_malloc, counted_free); }

namespace {
double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
}  // namespace

CoreScope::CoreScope(CoreStats* stats)
    : stats_(stats), base_(allocated_bytes()), start_(now_seconds()), start_cpu_(thread_cpu_seconds()) {
  reset_peak();
}

void CoreScope::restart_clock() {
  start_ = now_seconds();
  start_cpu_ = thread_cpu_seconds();
}

void CoreScope::finish() {
  if (!stats_) return;
  stats_->seconds = now_seconds() - start_;
  stats_->thread_cpu_seconds = thread_cpu_seconds() - start_cpu_;
  stats_->peak_bytes = peak_allocated_bytes() - base_;
}

}  // namespace semisimp::bench

using semisimp::bench::counted_aligned;
using semisimp::bench::counted_free;
using semisimp::bench::counted_malloc;
using semisimp::bench::throwing;

void* operator new(size_t size) { return throwing(counted_malloc(size)); }
void* operator new[](size_t size) { return throwing(counted_malloc(size)); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { return counted_malloc(size); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { return counted_malloc(size); }
void* operator new(size_t size, std::align_val_t al) { return throwing(counted_aligned(size, size_t(al))); }
void* operator new[](size_t size, std::align_val_t al) { return throwing(counted_aligned(size, size_t(al))); }
void* operator new(size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return counted_aligned(size, size_t(al));
}
void* operator new[](size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return counted_aligned(size, size_t(al));
}

void operator delete(void* p) noexcept { counted_free(p); }
void operator delete[](void* p) noexcept { counted_free(p); }
void operator delete(void* p, size_t) noexcept { counted_free(p); }
void operator delete[](void* p, size_t) noexcept { counted_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counted_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counted_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { counted_free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { counted_free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { counted_free(p); }
