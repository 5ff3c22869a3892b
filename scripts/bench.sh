#!/usr/bin/env bash
# Runs cefm's end-to-end benchmarks and prints a summary of medians:
#   1. the whole method and its stages vs CGAL's SDF segmentation (BM_Segment, BM_Cgal,
#      BM_CefmVsCgal) on PSB meshes of about 10K and 20K faces and a generated shape;
#      BM_CefmVsCgalSubdivided: the same on PSB 224 subdivided once (40K faces); BM_SharedRays:
#      the SDF's shared ray sets against every face casting, on PSB 224 subdivided twice;
#      BM_SegmentRefine: the method with and without the boundary refinement; BM_StandIn: the
#      coarse stand-in for finely meshed objects against the method on every face (647K, 1M);
#   2. the scaling series (BM_Scaling: 10K, 100K, 1M faces; BM_ScalingPsb: 4x subdivisions);
#   3. peak memory (/usr/bin/time -v) of `cefm segment` on the generated 1M-face mesh;
#   4. `cefm batch --threads 2` over every mesh of the PSB folder (wall time, one run);
#   5. with CEFM_BENCH_KERNELS=1, every other benchmark (the per-kernel ones) too.
# The script fails (exit 1, after the summary) when a benchmark reports an error (its own
# check failed or its input is missing), when a stated bound is broken (the growth of time
# per face over a scaling series: CEFM_BENCH_MAX_GROWTH, default 2.0), or when the batch
# leaves an input without its labels.
# Environment: CEFM_BUILD_DIR (default build/), CEFM_BENCH_OUT (default
# $CEFM_BUILD_DIR/bench-results),
# CEFM_BENCH_REPETITIONS (default 5), CEFM_BENCH_SCALING_REPETITIONS (default 3),
# CEFM_BENCH_SKIP_PIPELINE=1, CEFM_BENCH_SKIP_SCALING=1, CEFM_BENCH_SKIP_MEMORY=1,
# CEFM_BENCH_SKIP_BATCH=1, CEFM_BENCH_PIPELINE_FILTER (default
# ^BM_(Segment|SegmentRefine|Cgal|CefmVsCgal|CefmVsCgalSubdivided|SharedRays|StandIn)/),
# CEFM_BENCH_SCALING_FILTER (default ^BM_Scaling(Psb)?/), CEFM_BENCH_PSB_DIR (the PSB .off folder, default
# ../shared/data/psb/off: point it at all 380 meshes for the whole benchmark), CEFM_JOBS (build
# jobs, default 2).
# JSON results land in the output folder; the summary and the checks need jq.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${CEFM_BUILD_DIR:-$root/build}
out=${CEFM_BENCH_OUT:-$build/bench-results}
reps=${CEFM_BENCH_REPETITIONS:-5}
scaling_reps=${CEFM_BENCH_SCALING_REPETITIONS:-3}
mkdir -p "$out"

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCEFM_BUILD_BENCH=ON \
    -DCEFM_BUILD_TESTS=OFF
fi
cmake --build "$build" --target cefm cefm_bench -j "${CEFM_JOBS:-2}"
bench=$build/cefm_bench
cefm=$build/cefm
psb_dir=${CEFM_BENCH_PSB_DIR:-$root/../shared/data/psb/off}
export CEFM_BENCH_PSB_DIR=$psb_dir
max_growth=${CEFM_BENCH_MAX_GROWTH:-2.0}
failures=()

# check_errors JSON: records every benchmark of JSON that reported an error.
check_errors() {
  local bad
  bad=$(jq -r '.benchmarks[] | select(.error_occurred == true)
               | "\(.run_name // .name): \(.error_message // "error")"' "$1" | sort -u)
  if [ -n "$bad" ]; then
    while IFS= read -r line; do failures+=("benchmark error: $line"); done <<<"$bad"
  fi
  return 0
}
if ! command -v jq >/dev/null; then
  echo "bench.sh: jq is missing (Debian package 'jq'): it reads the results" >&2
  exit 1
fi

{
  echo "date:    $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "commit:  $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "cpu:     $(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -1), $(nproc) cores"
  echo "memory:  $(free -g | awk '/^Mem:/ {print $2 " GB"}')"
  echo "load:    $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) before the run"
} | tee "$out/machine.txt"

common=(--benchmark_repetitions="$reps" --benchmark_report_aggregates_only=true
        --benchmark_out_format=json)

if [ "${CEFM_BENCH_SKIP_PIPELINE:-0}" != 1 ]; then
  echo "== whole method vs CGAL ($reps repetitions, medians)"
  "$bench" --benchmark_filter="${CEFM_BENCH_PIPELINE_FILTER:-^BM_(Segment|SegmentRefine|Cgal|CefmVsCgal|CefmVsCgalSubdivided|SharedRays|StandIn)/}" \
    "${common[@]}" --benchmark_out="$out/pipeline.json"
  check_errors "$out/pipeline.json"
fi

if [ "${CEFM_BENCH_SKIP_SCALING:-0}" != 1 ]; then
  echo "== scaling ($scaling_reps repetitions, medians)"
  "$bench" --benchmark_filter="${CEFM_BENCH_SCALING_FILTER:-^BM_Scaling(Psb)?/}" \
    --benchmark_repetitions="$scaling_reps" \
    --benchmark_report_aggregates_only=true --benchmark_out_format=json \
    --benchmark_out="$out/scaling.json"
  check_errors "$out/scaling.json"
fi

if [ "${CEFM_BENCH_KERNELS:-0}" = 1 ]; then
  echo "== per-kernel benchmarks ($reps repetitions, medians)"
  "$bench" --benchmark_filter='-^BM_(Segment|SegmentRefine|Cgal|CefmVsCgal|CefmVsCgalSubdivided|SharedRays|StandIn|Scaling|ScalingPsb|WriteOff)/' \
    "${common[@]}" --benchmark_out="$out/kernels.json"
  check_errors "$out/kernels.json"
fi

if [ "${CEFM_BENCH_SKIP_MEMORY:-0}" != 1 ]; then
  if [ ! -x /usr/bin/time ]; then
    echo "bench.sh: /usr/bin/time is missing (Debian package 'time'); skipping peak memory" >&2
  else
    off=$out/revolution_1m.off
    echo "== peak memory of cefm segment on the generated 1M-face mesh ($off)"
    CEFM_BENCH_WRITE_OFF=$off "$bench" --benchmark_filter='^BM_WriteOff' >/dev/null
    : >"$out/memory.txt"
    for threads in 1 2; do
      /usr/bin/time -v "$cefm" segment "$off" -o "$out/revolution_1m.seg" --threads "$threads" \
        2>"$out/time-$threads.txt" >/dev/null
      rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$out/time-$threads.txt")
      wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$out/time-$threads.txt")
      echo "threads=$threads peak_rss_mb=$((rss / 1024)) wall=$wall" | tee -a "$out/memory.txt"
    done
    rm -f "$off"
  fi
fi

if [ "${CEFM_BENCH_SKIP_BATCH:-0}" != 1 ]; then
  mapfile -t inputs < <(find "$psb_dir" -maxdepth 1 -name '*.off' 2>/dev/null | sort)
  echo "== cefm batch --threads 2 over ${#inputs[@]} PSB meshes ($psb_dir)"
  if [ "${#inputs[@]}" = 0 ]; then
    failures+=("batch: no .off meshes in $psb_dir")
  else
    rm -rf "$out/batch"
    start=$(date +%s.%N)
    batch_rc=0
    "$cefm" batch "${inputs[@]}" --out-dir "$out/batch" --format seg --threads 2 --quiet \
      >/dev/null 2>"$out/batch.err" || batch_rc=$?
    end=$(date +%s.%N)
    done_count=$(find "$out/batch" -name '*.seg' 2>/dev/null | wc -l)
    seconds=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }')
    echo "batch meshes=${#inputs[@]} labelled=$done_count seconds=$seconds exit=$batch_rc" |
      tee "$out/batch.txt"
    if [ "$batch_rc" != 0 ] || [ "$done_count" != "${#inputs[@]}" ]; then
      failures+=("batch: exit $batch_rc, $done_count of ${#inputs[@]} meshes labelled ($out/batch.err)")
    fi
    rm -rf "$out/batch"
  fi
fi

echo "== summary (medians over repetitions)"
median_rows='.benchmarks[] | select(.aggregate_name == "median")'
[ -f "$out/pipeline.json" ] && jq -r "$median_rows"' | [.run_name,
    (.real_time | . * 10 | round / 10 | tostring) + " ms",
    "cpu " + (.cpu_time | . * 10 | round / 10 | tostring) + " ms",
    ((.label // "")), ([to_entries[] | select(.key | test("_ms$|parts|cgal_over_cefm|ns_per_face"))
    | "\(.key)=\(.value | . * 100 | round / 100)"] | join(" "))] | @tsv' \
  "$out/pipeline.json" | column -t -s $'\t' | tee "$out/summary.txt"

if [ -f "$out/scaling.json" ]; then
  jq -r "$median_rows"' | [.run_name, (.real_time | round | tostring) + " ms",
      "cpu " + (.cpu_time | round | tostring) + " ms", .label,
      "ns_per_face=\(.ns_per_face | round)",
      ([to_entries[] | select(.key | test("_ms$")) | "\(.key)=\(.value | round)"] | join(" "))]
      | @tsv' "$out/scaling.json" |
    column -t -s $'\t' | tee -a "$out/summary.txt"
  # Growth of the time per face, largest over smallest mesh of each series and thread count,
  # overall and per stage (the issue's bound is 1.5 for 1M vs 10K faces).
  jq -r '[.benchmarks[] | select(.aggregate_name == "median")]
      | group_by((.run_name | split("/")[0]) + "/" + (.run_name | split("/")[2]))[]
      | sort_by(.faces) | . as $g | $g[0] as $a | $g[-1] as $b
      | "growth \($b.run_name) vs \($a.run_name): time/face x\(($b.ns_per_face / $a.ns_per_face)
          * 100 | round / 100), cpu/face x\((($b.cpu_time / $b.faces) / ($a.cpu_time / $a.faces))
          * 100 | round / 100); per stage (wall): " +
        ([("topology", "sdf", "gmm", "graph_cut", "parts", "heuristic") as $s
          | "\($s) x\((($b[$s + "_ms"] / $b.faces) / (($a[$s + "_ms"] / $a.faces) + 1e-12))
              * 100 | round / 100)"] | join(" "))' "$out/scaling.json" |
    tee -a "$out/summary.txt"
  # The stated bound on that growth (wall time per face, largest over smallest mesh).
  broken=$(jq -r --argjson bound "$max_growth" '[.benchmarks[] | select(.aggregate_name == "median")]
      | group_by((.run_name | split("/")[0]) + "/" + (.run_name | split("/")[2]))[]
      | sort_by(.faces) | select(length > 1) | .[0] as $a | .[-1] as $b
      | ($b.ns_per_face / $a.ns_per_face) as $g | select($g > $bound)
      | "growth bound: \($b.run_name) vs \($a.run_name) time/face x\($g * 100 | round / 100) > \($bound)"' \
    "$out/scaling.json")
  if [ -n "$broken" ]; then
    while IFS= read -r line; do failures+=("$line"); done <<<"$broken"
  fi
fi
if [ -f "$out/memory.txt" ]; then cat "$out/memory.txt" >>"$out/summary.txt"; fi
if [ -f "$out/batch.txt" ]; then cat "$out/batch.txt" >>"$out/summary.txt"; fi
echo "summary written to $out/summary.txt"
if [ "${#failures[@]}" != 0 ]; then
  printf 'bench.sh: FAILED: %s\n' "${failures[@]}" | tee -a "$out/summary.txt" >&2
  exit 1
fi
