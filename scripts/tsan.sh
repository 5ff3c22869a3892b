#!/usr/bin/env bash
# ThreadSanitizer on cefm's parallel code: builds the suites below into build-tsan/ (or
# $CEFM_TSAN_BUILD_DIR) with -DCEFM_TSAN=ON and runs them with oneTBB held to two threads.
# Any report fails the run (halt_on_error).
#
# What is covered: every loop of src/core/parallel.h (parallel_for, parallel_invoke,
# parallel_for_each_fed), which tells TSan about its fork and join, so a chunk that reads or
# writes another chunk's range is reported. They run in the kernel suites (SDF, GMM and
# graph cut, fast marching and the heuristic splits, convexity and local depth, mesh repair,
# the renderer), in the final merge (test_merge), in the whole method as segment() and sdf()
# run it, one mesh at a time with its parts in parallel (test_api, and test_flow's tests of
# segment() alone), and in the PSB runner, which segments and scores models in parallel
# (test_psb).
# What is not: the flow graph of src/batch/flow.cpp (segment_files, batch, `cefm batch`).
# Debian's libtbb is not built with -fsanitize=thread, so TSan cannot see oneTBB pass a
# message from one node's thread to the next; every message looks like a race (several
# hundred reports per run of test_flow, none traced to cefm). So test_flow runs only its
# tests that need no flow graph (FLOW_FREE below), and test_batch_crash not at all. The flow
# graph's determinism is checked instead by test_flow (labels identical for 1, 2 and 8
# threads) and by the ASan+UBSan suite at one and two threads. tests/tsan.supp lists what is
# suppressed: only reports whose innermost frame is oneTBB's own header code, and calls made
# from inside libtbb and libembree. Extra arguments go to CMake's configure step.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${CEFM_TSAN_BUILD_DIR:-$root/build-tsan}
jobs=${CEFM_JOBS:-$(nproc)}
tests=(test_sdf test_stage1 test_fast_marching test_stage2_geom test_mesh test_render test_merge
       test_api test_psb test_flow)
# test_flow's tests that call segment() alone, not segment_files or batch. test_mesh's
# whole-method test is left out: there a graph-cut solver built on the main thread's stack is
# reported against an atomic write oneTBB's uninstrumented wait made to the same stack slot
# in an earlier parallel call (isolate_within_arena), one run in two; test_api covers
# segment() itself. test_api's ArraysOfEveryLayoutAndTypeGiveTheSameMesh meets the same report
# every run: an object's mesh built on the main thread's stack (object_mesh, in the
# object_prepare step) against the atomic write a oneTBB worker of the file's Embree build
# (prepare) made to that slot, its stack not restorable; its other segment() tests run.
declare -A filter=([test_flow]="Shard.*:FlowTest.CancelFlagStopsSegment"
                   [test_mesh]="-Orient.InsideOutMeshSegmentsLikeTheOriginal"
                   [test_api]="-Api.ArraysOfEveryLayoutAndTypeGiveTheSameMesh")
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCEFM_WERROR=ON \
  -DCEFM_BUILD_BENCH=OFF -DCEFM_TSAN=ON "$@"
cmake --build "$build" -j "$jobs" --target tsan_canary "${tests[@]}"
export TSAN_OPTIONS="suppressions=$root/tests/tsan.supp halt_on_error=1 second_deadlock_stack=1 print_suppressions=1 ${TSAN_OPTIONS:-}"
export CEFM_TEST_THREADS=${CEFM_TEST_THREADS:-2}
status=0
# The lane must be able to fail: a loop whose chunks write outside their ranges is reported,
# the same loop without the stray write is not.
echo "== TSan: canary"
if ! "$build/tests/tsan_canary"; then
  echo "== TSan: the clean canary loop was reported"
  status=1
fi
if "$build/tests/tsan_canary" racy >"$build/tsan_canary.log" 2>&1 ||
   ! grep -q "ThreadSanitizer: data race" "$build/tsan_canary.log"; then
  echo "== TSan: the racy canary loop was NOT reported"
  status=1
else
  echo "== TSan: the racy canary loop was reported, as it must be"
fi
for t in "${tests[@]}"; do
  echo "== TSan: $t (CEFM_TEST_THREADS=$CEFM_TEST_THREADS)"
  if ! "$build/tests/$t" --gtest_filter="${filter[$t]:-*}"; then
    echo "== TSan: $t FAILED"
    status=1
  fi
done
exit $status
