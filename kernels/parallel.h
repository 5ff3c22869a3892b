// The one seam through which cefm's kernels run loops in parallel.
//
// `parallel_for(n, grain, body)` calls body(begin, end) over disjoint ranges covering
// [0, n). It uses oneTBB (inside the caller's task arena, isolated so nested work never
// steals unrelated tasks) unless the build defines CEFM_SERIAL or n is below `grain`, in
// which case it runs in order on the calling thread. Bodies must write only to their own
// range, so results never depend on the thread count.
#pragma once

#include <cstddef>

#if !defined(CEFM_SERIAL)
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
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
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  });
#endif
}

}  // namespace cefm
