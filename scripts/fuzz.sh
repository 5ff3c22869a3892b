#!/usr/bin/env bash
# Builds the libFuzzer targets of cefm's readers (fuzz/: OFF, OBJ, PLY, .seg, glTF, GLB) with
# clang, -fsanitize=fuzzer,address,undefined, into build-fuzz/ (or $CEFM_FUZZ_BUILD_DIR), seeds
# each from real files and runs it for a bounded number of executions. Exits non-zero when a
# target finds a crash, leak, sanitizer report or timeout; the input is then in
# <build>/artifacts/ (turn it into a file in tests/bad_inputs/ with its expected error).
#
#   scripts/fuzz.sh [--ci] [--runs N] [--max-len BYTES] [--timeout SECONDS]
#                   [--max-time SECONDS] [TARGET...]
#
# TARGET is one of off obj ply seg gltf glb (default: all). --ci is the short run CI makes:
# 4000 executions per target, at most 60 s each. The defaults: 20000 executions, inputs up to
# 16 KiB (64 KiB for glTF and GLB), 10 s per input, 300 s per target. Seeds come from tests/bad_inputs/, small samples
# written here, ../shared/data (when present) and /usr/share/assimp/models (assimp-testmodels,
# when installed); they are regenerated on every run, into <build>/corpus/<target>/, where
# libFuzzer also keeps what it finds interesting.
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
    --runs) runs=$2; shift ;;
    --max-len) max_len=$2; shift ;;
    --timeout) timeout=$2; shift ;;
    --max-time) max_time=$2; shift ;;
    off|obj|ply|seg|gltf|glb) targets+=("$1") ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
  shift
done
[ ${#targets[@]} -gt 0 ] || targets=(off obj ply seg gltf glb)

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

len_for() {  # glTF documents with inlined buffers are larger: they get four times max_len
  case "$1" in gltf|glb) echo $((max_len * 4)) ;; *) echo "$max_len" ;; esac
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

# Small samples of each format, valid and odd.
printf 'OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n' |
  write_seed off tetra
printf 'COFF\n# comment\n5 1 0\n0 0 0\n1 0 0\n1 1 0\n0.5 1.5 0\n0 1 0\n5 0 1 2 3 4 255 0 0\n' |
  write_seed off pentagon
printf 'OFF 3 1 0\n0 0 0\n1e300 0 0\n0 -1e-300 0\n3 0 1 2\n' | write_seed off extremes
printf '%s\n' 'v 0 0 0' 'v 1 0 0' 'v 0 1 0' 'v 0 0 1' 'vt 0 0' 'vn 0 0 1' 'g a' 'usemtl m' \
  'f 1/1/1 3/1/1 2/1/1' 'f -4 -3 -1' 'f 1//1 4//1 3//1' 'f 2 3 4' | write_seed obj tetra
printf '%s\n' 'o q' 'v 0 0 0 1' 'v 1 0 0' 'v 1 1 0' 'v 0 1 0' 'f 1 2 3 4' 'l 1 2' 'p 3' 's off' |
  write_seed obj quad
printf '%s\n' ply 'format ascii 1.0' 'comment c' 'element vertex 4' 'property float x' \
  'property float y' 'property float z' 'element face 2' \
  'property list uchar int vertex_indices' end_header '0 0 0' '1 0 0' '1 1 0' '0 1 0' \
  '3 0 1 2' '4 0 2 3 1' | write_seed ply ascii
{
  printf '%s\n' ply 'format binary_little_endian 1.0' 'element vertex 3' 'property float x' \
    'property float y' 'property float z' 'element face 1' \
    'property list uchar uint vertex_indices' 'property uchar red' end_header
  printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00'
  printf '\x03\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00\x07'
} | write_seed ply binary_le
{
  printf '%s\n' ply 'format binary_big_endian 1.0' 'element vertex 3' 'property double x' \
    'property double y' 'property double z' 'element face 1' \
    'property list uchar int vertex_indices' end_header
  printf '\x00\x00\x00\x00\x00\x00\x00\x00%.0s' 1 2 3 4
  printf '\x3f\xf0\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x00\x00\x00\x00\x00\x00%.0s' 1 2 3
  printf '\x3f\xf0\x00\x00\x00\x00\x00\x00'
  printf '\x03\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x02'
} | write_seed ply binary_be
printf '0\n0\n1\n1\n2\n' | write_seed seg five
printf '3\r\n1\r\n' | write_seed seg crlf
# A one-triangle glTF with its buffer as a data URI (3 float positions + 3 ushort indices).
tri_b64=AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=
{
  printf '{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],'
  printf '"nodes":[{"mesh":0,"translation":[1,2,3]}],'
  printf '"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],'
  printf '"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",'
  printf '"min":[0,0,0],"max":[1,1,0]},'
  printf '{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],'
  printf '"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},'
  printf '{"buffer":0,"byteOffset":36,"byteLength":6}],'
  printf '"buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,%s"}]}' \
    "$tri_b64"
} | write_seed gltf triangle

# Every file of a matching extension under the in-repo corpus and the data folders.
while IFS= read -r -d '' f; do
  e=${f##*.}
  add_seed "${e,,}" "$f"
done < <(find "$root/tests/bad_inputs" "$data/gltf" "$data/psb/synthetic" "$assimp" -type f \
  -size -256k \( -iname '*.off' -o -iname '*.obj' -o -iname '*.ply' -o -iname '*.seg' \
  -o -iname '*.gltf' -o -iname '*.glb' \) -print0 2>/dev/null || true)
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
  "$build/fuzz/fuzz_$t" -runs="$runs" -max_len="$(len_for "$t")" -timeout="$timeout" \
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
