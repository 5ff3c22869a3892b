#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (-fno-sanitize-recover=all:
# the first report ends the test), built into build-asan/ (or $CEFM_ASAN_BUILD_DIR), run
# twice: with oneTBB held to one thread (CEFM_TEST_THREADS=1) and to two. Slow PSB tests,
# Slurm tests and the install test (its consumer is built without the sanitizers, which an
# instrumented libcefm cannot serve) are left out. Extra arguments go to CMake's configure step.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${CEFM_ASAN_BUILD_DIR:-$root/build-asan}
jobs=${CEFM_JOBS:-$(nproc)}
CEFM_BUILD_DIR=$build "$root/scripts/build.sh" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCEFM_SANITIZE=ON -DCEFM_BUILD_BENCH=OFF "$@"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# The browser tests (label browser) are left out: they exercise the pages' script in Chromium,
# and the C++ that writes them runs here in test_view. So are the Blender add-on's (label
# blender): sanitizer builds have no Python package for Blender to import, and the library
# calls it makes run here through the C++ suites.
for threads in 1 2; do
  echo "== ASan+UBSan suite, CEFM_TEST_THREADS=$threads"
  start=$(date +%s)
  CEFM_TEST_THREADS=$threads ctest --test-dir "$build" --output-on-failure -j "$jobs" \
    --timeout 1200 -LE 'slow|slurm|install|browser|blender'
  echo "== CEFM_TEST_THREADS=$threads: $(( $(date +%s) - start )) s"
done
