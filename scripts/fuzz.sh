#!/usr/bin/env bash
# Builds the libFuzzer targets of cefm's readers (fuzz/: OFF, OBJ, PLY, STL, .seg, glTF, GLB)
# and of the GLB writer (glb_roundtrip: write, then read back) with clang,
# -fsanitize=fuzzer,address,undefined, into build-fuzz/ (or $CEFM_FUZZ_BUILD_DIR), seeds each
# and runs it for a bounded number of executions. Exits non-zero when a target finds a crash,
# leak, sanitizer report or timeout; the input is then in <build>/artifacts/ (turn it into a
# file in tests/bad_inputs/ with its expected error, or a regression test).
#
#   scripts/fuzz.sh [--ci | --long] [--runs N] [--max-len BYTES] [--timeout SECONDS]
#                   [--max-time SECONDS] [TARGET...]
#
# TARGET is one of off obj ply stl seg gltf glb glb_roundtrip (default: all). --ci is the short
# run CI makes: 4000 executions per target, at most 60 s each. --long is the deep run: 1,000,000
# executions per target with no time limit (hours on two cores). The defaults: 20000
# executions, inputs up to 16 KiB (64 KiB for glTF and GLB, 4 KiB for the round trip), 10 s
# per input, 300 s per target (--max-time 0: no limit). Seeds come from fuzz/corpus/<target>/
# (committed), tests/bad_inputs/ (the bad-input corpus), ../shared/data (when present) and
# /usr/share/assimp/models (assimp-testmodels, when installed); they are copied on every run
# into <build>/corpus/<target>/, where libFuzzer also keeps what it finds interesting. The
# text formats get a dictionary of their keywords (fuzz/dict/<format>.dict).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${CEFM_FUZZ_BUILD_DIR:-$root/build-fuzz}
jobs=${CEFM_JOBS:-2}
runs=20000
max_len=16384
timeout=10
max_time=300
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --ci) runs=4000; max_time=60 ;;
    --long) runs=1000000; max_time=0 ;;
    --runs) runs=$2; shift ;;
    --max-len) max_len=$2; shift ;;
    --timeout) timeout=$2; shift ;;
    --max-time) max_time=$2; shift ;;
    off|obj|ply|stl|seg|gltf|glb|glb_roundtrip) targets+=("$1") ;;
    -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
  shift
done
[ ${#targets[@]} -gt 0 ] || targets=(off obj ply stl seg gltf glb glb_roundtrip)

cxx=${CEFM_FUZZ_CXX:-}
if [ -z "$cxx" ]; then
  for c in clang++ clang++-14 clang++-15 clang++-16; do
    if command -v "$c" >/dev/null; then cxx=$c; break; fi
  done
fi
[ -n "$cxx" ] || { echo "fuzz.sh: clang++ not found (apt-get install clang)" >&2; exit 2; }

mkdir -p "$build"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCEFM_BUILD_FUZZ=ON -DCEFM_BUILD_TESTS=OFF -DCEFM_BUILD_BENCH=OFF \
  >"$build/configure.log" 2>&1 || { cat "$build/configure.log" >&2; exit 2; }
fuzzers=()
for t in "${targets[@]}"; do fuzzers+=("fuzz_$t"); done
cmake --build "$build" -j "$jobs" --target "${fuzzers[@]}"

# --- Seeds -------------------------------------------------------------------------------
seed_start=$SECONDS
corpus=$build/corpus
artifacts=$build/artifacts
mkdir -p "$artifacts"
data=$root/../shared/data
assimp=/usr/share/assimp/models

len_for() {  # glTF documents with inlined buffers are larger: they get four times max_len;
  # a round trip writes and reads two documents per input: a quarter (about 1000 triangles)
  case "$1" in gltf|glb) echo $((max_len * 4)) ;; glb_roundtrip) echo $((max_len / 4)) ;;
    *) echo "$max_len" ;; esac
}
add_seed() {  # add_seed TARGET FILE: copies FILE (its first max_len bytes) into the corpus
  local t=$1 f=$2
  [ -f "$f" ] && [ -d "$corpus/$t" ] || return 0
  head -c "$(len_for "$t")" "$f" >"$corpus/$t/seed-$(cksum <"$f" | cut -d' ' -f1)"
}
write_seed() {  # write_seed TARGET NAME: stdin into the corpus
  [ -d "$corpus/$1" ] || { cat >/dev/null; return 0; }
  cat >"$corpus/$1/gen-$2"
}

for t in "${targets[@]}"; do mkdir -p "$corpus/$t"; done

# The committed seeds (fuzz/corpus/<target>/: small valid and odd samples of each format).
for t in "${targets[@]}"; do
  for f in "$root/fuzz/corpus/$t"/*; do
    add_seed "$t" "$f"
  done
done

# Every file of a matching extension under the in-repo corpus and the data folders.
while IFS= read -r -d '' f; do
  e=${f##*.}
  add_seed "${e,,}" "$f"
done < <(find "$root/tests/bad_inputs" "$data/gltf" "$data/psb/synthetic" "$assimp" -type f \
  -size -256k \( -iname '*.off' -o -iname '*.obj' -o -iname '*.ply' -o -iname '*.stl' \
  -o -iname '*.seg' -o -iname '*.gltf' -o -iname '*.glb' \) -print0 2>/dev/null || true)
# A few real PSB meshes and human segmentations (each truncated to max_len).
for id in 1 21 181; do
  add_seed off "$data/psb/off/$id.off"
  add_seed seg "$data/psb/seg/$id/${id}_0.seg"
done
# glTF files with external .bin buffers: the same documents with the buffers inlined.
if [ -d "$assimp" ] && [ -d "$corpus/gltf" ]; then
  while IFS= read -r -d '' g; do
    dir=$(dirname "$g")
    script=()
    for name in $(grep -o '"uri" *: *"[^"/]*\.bin"' "$g" | sed 's/.*"\([^"]*\)"$/\1/' | sort -u); do
      bin=$dir/$name
      [ -f "$bin" ] && [ "$(stat -c %s "$bin")" -le 65536 ] || continue
      script+=(-e "s|\"${name//./\\.}\"|\"data:application/octet-stream;base64,$(base64 -w0 "$bin")\"|g")
    done
    [ ${#script[@]} -gt 0 ] || continue
    sed "${script[@]}" "$g" | write_seed gltf "inlined-$(basename "$g")"
  done < <(find "$assimp/glTF2" -name '*.gltf' -size -64k -print0 2>/dev/null || true)
fi

echo "fuzz.sh: seed corpora ready in $((SECONDS - seed_start)) s"

# --- Runs --------------------------------------------------------------------------------
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
failed=()
summary=()
for t in "${targets[@]}"; do
  log=$build/fuzz_$t.log
  seeds=$(find "$corpus/$t" -type f | wc -l)
  start=$SECONDS
  status=0
  dict=()
  case "$t" in off|obj|ply|stl|gltf) dict=(-dict="$root/fuzz/dict/$t.dict") ;;
    glb) dict=(-dict="$root/fuzz/dict/gltf.dict") ;; esac  # its JSON chunk
  "$build/fuzz/fuzz_$t" "${dict[@]}" -runs="$runs" -max_len="$(len_for "$t")" -timeout="$timeout" \
    -max_total_time="$max_time" -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts/$t-" "$corpus/$t" >"$log" 2>&1 || status=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  line="fuzz_$t: ${execs:-?} executions from $seeds seeds in $((SECONDS - start)) s"
  if [ "$status" -ne 0 ]; then
    failed+=("$t")
    line="$line: FINDING (exit $status), see $log and $artifacts/$t-*"
    grep -E 'ERROR: |runtime error|fuzz invariant|SUMMARY' "$log" | head -5 >&2 || true
  else
    line="$line: no finding"
  fi
  summary+=("$line")
  echo "$line"
done
echo "fuzz.sh: ${#targets[@]} targets, -runs=$runs -max_len=$max_len -timeout=$timeout"
for s in "${summary[@]}"; do echo "  $s"; done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: findings in: ${failed[*]}" >&2
  exit 1
fi
