#!/usr/bin/env bash
# Throughput of `cefm batch` over a folder of meshes (default: the 76 PSB development meshes):
# runs it with --threads 1 and --threads 2 (alternating, --repeat times each) under
# /usr/bin/time and prints, per thread count, the median wall seconds, meshes per second, CPU
# use (user+sys over wall, 100% = one core busy) and peak memory, then the 2-vs-1 speed-up.
# Targets it checks (reported, and the exit code with --check): 2 threads at least 1.8x as
# fast as 1, and the whole folder in at most 15 s with 2 threads.
#
#   scripts/bench-batch.sh [--cefm PATH] [--data DIR] [--repeat R] [--threads "1 2"] [--check]
#
# Environment: CEFM_BUILD_DIR (default build/; cefm is built there when missing), CEFM_JOBS.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${CEFM_BUILD_DIR:-$root/build}
cefm=
data=$root/../shared/data/psb/off
repeat=1
thread_counts="1 2"
check=0
while [ $# -gt 0 ]; do
  case $1 in
    --cefm) cefm=${2:?}; shift 2 ;;
    --data) data=${2:?}; shift 2 ;;
    --repeat) repeat=${2:?}; shift 2 ;;
    --threads) thread_counts=${2:?}; shift 2 ;;
    --check) check=1; shift ;;
    -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench-batch.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
case $repeat in '' | *[!0-9]* | 0) echo "bench-batch.sh: --repeat needs R >= 1" >&2; exit 2 ;; esac
if [ ! -x /usr/bin/time ]; then
  echo "bench-batch.sh: /usr/bin/time missing (apt-get install time)" >&2
  exit 2
fi
if [ -z "$cefm" ]; then
  cefm=$build/cefm
  if [ ! -x "$cefm" ]; then
    if [ ! -f "$build/CMakeCache.txt" ]; then
      cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCEFM_BUILD_TESTS=OFF
    fi
    cmake --build "$build" --target cefm -j "${CEFM_JOBS:-2}"
  fi
fi
[ -d "$data" ] || { echo "bench-batch.sh: no mesh folder $data" >&2; exit 2; }
# The files cefm batch picks up in a folder (recursively, by extension).
meshes=$(find "$data" -type f \( -iname '*.off' -o -iname '*.obj' -o -iname '*.ply' \
  -o -iname '*.gltf' -o -iname '*.glb' \) | wc -l)
[ "$meshes" -gt 0 ] || { echo "bench-batch.sh: no meshes in $data" >&2; exit 2; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "cefm batch over $meshes meshes in $data; $(nproc) cores; repeat $repeat"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"

# One run: prints "wall user sys maxrss_kb".
run_once() {
  local threads=$1 out=$tmp/out-$1
  rm -rf "$out"
  /usr/bin/time -f '%e %U %S %M' -o "$tmp/time" \
    "$cefm" batch "$data" --out-dir "$out" --threads "$threads" --quiet >/dev/null
  local count
  count=$(find "$out" -name '*.seg' | wc -l)
  if [ "$count" -ne "$meshes" ]; then
    echo "bench-batch.sh: --threads $threads wrote $count of $meshes outputs" >&2
    exit 1
  fi
  cat "$tmp/time"
}

declare -A samples
for ((r = 1; r <= repeat; r++)); do
  for t in $thread_counts; do
    line=$(run_once "$t")
    samples[$t]+="$line"$'\n'
    read -r wall user sys rss <<< "$line"
    printf '  run %d, %d thread(s): %6.2f s wall, %6.2f s user, %5.2f s sys\n' \
      "$r" "$t" "$wall" "$user" "$sys"
  done
done

# Median of the runs, ordered by wall time.
median_line() {
  local sorted n
  sorted=$(printf '%s' "${samples[$1]}" | sort -n -k1,1)
  n=$(printf '%s\n' "$sorted" | grep -c .)
  printf '%s\n' "$sorted" | sed -n "$(((n + 1) / 2))p"
}

echo
printf '%-8s %9s %9s %9s %9s %10s\n' threads wall_s meshes/s cpu_% cpu_s max_rss_MB
declare -A wall_of cpu_of
for t in $thread_counts; do
  read -r wall user sys rss <<< "$(median_line "$t")"
  wall_of[$t]=$wall
  cpu_of[$t]=$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')
  awk -v t="$t" -v w="$wall" -v u="$user" -v s="$sys" -v m="$rss" -v n="$meshes" 'BEGIN {
    printf "%-8s %9.2f %9.2f %9.0f %9.2f %10.0f\n", t, w, n / w, 100 * (u + s) / w, u + s, m / 1024
  }'
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

status=0
if [ -n "${wall_of[1]:-}" ] && [ -n "${wall_of[2]:-}" ]; then
  verdict=$(awk -v a="${wall_of[1]}" -v b="${wall_of[2]}" -v c="${cpu_of[1]}" -v n="$meshes" \
    'BEGIN {
    r = a / b
    printf "speed-up 2 vs 1 thread: %.2fx (target >= 1.8x: %s)\n", r, (r >= 1.8) ? "met" : "MISSED"
    printf "2 threads, whole set: %.2f s (target <= 15 s: %s)\n", b, (b <= 15) ? "met" : "MISSED"
    printf "CPU work: %.2f s per mesh; on 2 idle cores the set takes at least %.2f s\n", \
      c / n, c / 2
  }')
  echo "$verdict"
  if grep -q MISSED <<< "$verdict"; then status=1; fi
fi
[ "$check" -eq 1 ] || status=0
exit "$status"
