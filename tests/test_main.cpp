// The main of every cefm test executable: GoogleTest's, plus one knob for the thread count.
// When the environment sets CEFM_TEST_THREADS=N (N >= 1), the whole run is held to N oneTBB
// worker threads by a tbb::global_control, so that the suite can be run serially (N=1) and
// with a fixed small pool (N=2) whatever the machine's core count. Tests that open their own
// global_control still do so; oneTBB then applies the smallest limit in force.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <memory>

namespace {

// The thread count CEFM_TEST_THREADS asks for, or 0 when unset; exits on a malformed value so
// that a typo does not silently run the suite with every core.
size_t requested_threads() {
  const char* s = std::getenv("CEFM_TEST_THREADS");
  if (s == nullptr || *s == '\0') return 0;
  char* end = nullptr;
  const long n = std::strtol(s, &end, 10);
  if (*end != '\0' || n < 1 || n > 4096) {
    std::fprintf(stderr, "CEFM_TEST_THREADS must be a positive integer, not '%s'\n", s);
    std::exit(2);
  }
  return static_cast<size_t>(n);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  std::unique_ptr<tbb::global_control> limit;
  if (const size_t n = requested_threads(); n > 0) {
    limit = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, n);
    // Not while listing: test discovery parses that output.
    if (!::testing::GTEST_FLAG(list_tests)) {
      std::printf("CEFM_TEST_THREADS=%zu: oneTBB parallelism limited to %zu\n", n,
                  tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    }
  }
  return RUN_ALL_TESTS();
}
