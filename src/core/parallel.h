// The one seam through which cefm's kernels run loops in parallel.
//
// `parallel_for(n, grain, body)` calls body(begin, end) over disjoint ranges covering
// [0, n). It uses oneTBB (inside the caller's task arena, isolated so nested work never
// steals unrelated tasks) unless the build defines CEFM_SERIAL or n is below `grain`, in
// which case it runs in order on the calling thread. Bodies must write only to their own
// range, so results never depend on the thread count.
//
// `parallel_invoke(a, b)` runs a() and b() as a two-item parallel_for: side by side when a
// thread is free, a then b under CEFM_SERIAL.
//
// `parallel_for_each_fed(items, body)` calls body(item, feed) for every item and for every
// item a body passes to feed(T&&), in any order and on any thread; bodies must not share
// unguarded state. Under CEFM_SERIAL it runs in order on the calling thread (items in
// order, fed items after them, first fed first).
//
// Under ThreadSanitizer the loops tell TSan about their fork and join (Debian's oneTBB is not
// instrumented, so TSan cannot see them): everything written before the call happens before
// every chunk (every body, and everything a body wrote before feeding an item happens before
// that item's body), and every chunk before the return. A chunk that touches another
// chunk's range is still reported.
#pragma once

#include <cstddef>

#if !defined(CEFM_SERIAL)
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_for_each.h>
#include <tbb/task_arena.h>
#endif

#include <deque>
#include <mutex>
#include <utility>
#include <vector>

#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace cefm {

namespace parallel_detail {
#if defined(__SANITIZE_THREAD__)
// The happens-before token of the loops below: every chunk or body acquires it when it
// starts and releases it when it ends or hands work on.
inline char token = 0;
inline void acquire() { __tsan_acquire(&token); }
inline void release() { __tsan_release(&token); }
#else
inline void acquire() {}
inline void release() {}
#endif
}  // namespace parallel_detail

template <typename T, typename Body>
void parallel_for_each_fed(std::vector<T> items, const Body& body) {
#if defined(CEFM_SERIAL)
  std::deque<T> queue(std::make_move_iterator(items.begin()), std::make_move_iterator(items.end()));
  const auto feed = [&queue](T&& item) { queue.push_back(std::move(item)); };
  while (!queue.empty()) {
    T item = std::move(queue.front());
    queue.pop_front();
    body(item, feed);
  }
#else
  // Items travel as plain pointers: a fed item is moved into `fed` (under a mutex, which TSan
  // sees) before the feeder releases and hands its address on, so oneTBB's own code, which
  // TSan cannot see into, only ever copies a pointer. oneTBB copies the loop body into the
  // tasks other threads run; the copy acquires before reading its source and releases after.
  struct Fed {
    std::mutex mutex;
    std::deque<T> items;  // stable addresses as it grows
  };
  struct Each {
    const Body* body;
    Fed* fed;
    Each(const Body* b, Fed* f) : body(b), fed(f) {}
    Each(const Each& other)
        : body((parallel_detail::acquire(), other.body)), fed(other.fed) {
      parallel_detail::release();
    }
    Each& operator=(const Each&) = delete;
    void operator()(T* item, tbb::feeder<T*>& feeder) const {
      parallel_detail::acquire();
      Fed* store = fed;
      const auto feed = [&feeder, store](T&& next) {
        T* address = nullptr;
        {
          std::lock_guard<std::mutex> lock(store->mutex);
          address = &store->items.emplace_back(std::move(next));
        }
        parallel_detail::release();
        feeder.add(address);
      };
      (*body)(*item, feed);
      parallel_detail::release();
    }
  };
  Fed fed;
  std::vector<T*> roots(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) roots[i] = &items[i];
  // Plain pointers for the range: oneTBB's own code then does all the stepping through it.
  // Everything the tasks read, the body wrapper included, is written before the release.
  T** const first = roots.data();
  T** const last = first + roots.size();
  const Each each(&body, &fed);
  parallel_detail::release();
  tbb::this_task_arena::isolate([&] { tbb::parallel_for_each(first, last, each); });
  parallel_detail::acquire();
#endif
}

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
  struct Chunk {
    const Body* body;
    explicit Chunk(const Body* b) : body(b) {}
    // The acquire comes first, before the member is written: the task's memory may be one
    // oneTBB's pool recycled from a chunk another thread ran.
    Chunk(const Chunk& other) : body((parallel_detail::acquire(), other.body)) {
      parallel_detail::release();
    }
    Chunk& operator=(const Chunk&) = delete;
    void operator()(const tbb::blocked_range<std::size_t>& r) const {
      parallel_detail::acquire();
      (*body)(r.begin(), r.end());
      parallel_detail::release();
    }
  };
  parallel_detail::release();
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain), Chunk(&body));
  });
  parallel_detail::acquire();
#else
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  });
#endif
#endif
}

template <typename A, typename B>
void parallel_invoke(const A& a, const B& b) {
  parallel_for(2, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t task = begin; task < end; ++task) {
      if (task == 0) {
        a();
      } else {
        b();
      }
    }
  });
}

}  // namespace cefm
