// Built only with -DCEFM_TSAN=ON: proves the ThreadSanitizer lane can fail. Run with an
// argument, every chunk of a cefm::parallel_for also writes element 0, outside its own range:
// scripts/tsan.sh requires TSan to report that race. Without an argument the loop is clean
// and must pass, so the annotations in kernels/parallel.h hide nothing they should not.
#include "core/parallel.h"

#include <tbb/global_control.h>

#include <cstdio>
#include <vector>

int main(int argc, char**) {
  const tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
  const bool stray = argc > 1;
  std::vector<double> out(100000, 0.0);
  for (int rep = 0; rep < 20; ++rep) {
    cefm::parallel_for(out.size(), 64, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) out[i] = 0.5 * static_cast<double>(i);
      if (stray) out[0] += 1.0;
    });
  }
  std::printf("tsan_canary: %s loop done (%g)\n", stray ? "racy" : "clean", out[1]);
  return 0;
}
