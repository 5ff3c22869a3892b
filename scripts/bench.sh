#!/usr/bin/env bash
# Runs cefm's end-to-end benchmarks and prints a summary of medians:
#   1. the whole method and its stages vs CGAL's SDF segmentation (BM_Segment, BM_Cgal,
#      BM_CefmVsCgal) on PSB meshes of about 10K and 20K faces and a generated shape;
#   2. the scaling series (BM_Scaling: 10K, 100K, 1M faces; BM_ScalingPsb: 4x subdivisions);
#   3. peak memory (/usr/bin/time -v) of `cefm segment` on the generated 1M-face mesh;
#   4. with CEFM_BENCH_KERNELS=1, every other benchmark (the per-kernel ones) too.
# Environment: CEFM_BUILD_DIR (default build/), CEFM_BENCH_OUT (default
# $CEFM_BUILD_DIR/bench-results),
# CEFM_BENCH_REPETITIONS (default 5), CEFM_BENCH_SCALING_REPETITIONS (default 3),
# CEFM_BENCH_SKIP_PIPELINE=1, CEFM_BENCH_SKIP_SCALING=1, CEFM_BENCH_SKIP_MEMORY=1,
# CEFM_BENCH_SCALING_FILTER (default ^BM_Scaling(Psb)?/), CEFM_JOBS (build jobs, default 2).
# JSON results land in the output folder; the summary needs jq.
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
  "$bench" --benchmark_filter='^BM_(Segment|Cgal|CefmVsCgal)/' "${common[@]}" \
    --benchmark_out="$out/pipeline.json"
fi

if [ "${CEFM_BENCH_SKIP_SCALING:-0}" != 1 ]; then
  echo "== scaling ($scaling_reps repetitions, medians)"
  "$bench" --benchmark_filter="${CEFM_BENCH_SCALING_FILTER:-^BM_Scaling(Psb)?/}" \
    --benchmark_repetitions="$scaling_reps" \
    --benchmark_report_aggregates_only=true --benchmark_out_format=json \
    --benchmark_out="$out/scaling.json"
fi

if [ "${CEFM_BENCH_KERNELS:-0}" = 1 ]; then
  echo "== per-kernel benchmarks ($reps repetitions, medians)"
  "$bench" --benchmark_filter='-^BM_(Segment|Cgal|CefmVsCgal|Scaling|ScalingPsb|WriteOff)/' \
    "${common[@]}" --benchmark_out="$out/kernels.json"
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

if ! command -v jq >/dev/null; then
  echo "bench.sh: jq not found; results are in $out/*.json" >&2
  exit 0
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
fi
[ -f "$out/memory.txt" ] && cat "$out/memory.txt" >>"$out/summary.txt"
echo "summary written to $out/summary.txt"
