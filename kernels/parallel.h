// The one seam through which cefm's kernels run loops in parallel.
//
// `parallel_for(n, grain, body)` calls body(begin, end) over disjoint ranges covering
// [0, n). It uses oneTBB (inside the caller's task arena, isolated so nested work never
// steals unrelated tasks) unless the build defines CEFM_SERIAL or n is below `grain`, in
// which case it runs in order on the calling thread. Bodies must write only to their own
// range, so results never depend on the thread count.
//
// Under ThreadSanitizer the loop tells TSan about its fork and join (Debian's oneTBB is not
// instrumented, so TSan cannot see them): everything written before the call happens before
// every chunk, and every chunk before the return. A chunk that touches another chunk's range
// is still reported.
#pragma once

#include <cstddef>

#if !defined(CEFM_SERIAL)
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#endif

#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace cefm {

template <typename Body>
void parallel_for(std::size_t n, std::size_t grain, const Body& body) {
  if (n == 0) return;
#if defined(CEFM_SERIAL)
  (void)grain;
  body(std::size_t{0}, n);
#else
  if (grain == 0) grain = 1;
  if (n <= grain) {
    body(std::size_t{0}, n);
    return;
  }
#if defined(__SANITIZE_THREAD__)
  // oneTBB copies the loop body into the task that another thread runs, after the range it
  // splits off; each copy acquires before reading its source and releases after writing,
  // and every chunk acquires before touching either. Chunks
  // that overlap in time stay unordered, so a chunk that strays into another's range is
  // reported.
  static char token = 0;
  struct Chunk {
    const Body* body;
    explicit Chunk(const Body* b) : body(b) {}
    // The acquire comes first, before the member is written: the task's memory may be one
    // oneTBB's pool recycled from a chunk another thread ran.
    Chunk(const Chunk& other) : body((__tsan_acquire(&token), other.body)) {
      __tsan_release(&token);
    }
    Chunk& operator=(const Chunk&) = delete;
    void operator()(const tbb::blocked_range<std::size_t>& r) const {
      __tsan_acquire(&token);
      (*body)(r.begin(), r.end());
      __tsan_release(&token);
    }
  };
  __tsan_release(&token);
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain), Chunk(&body));
  });
  __tsan_acquire(&token);
#else
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  });
#endif
#endif
}

}  // namespace cefm
