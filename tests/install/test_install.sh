#!/usr/bin/env bash
# The installed package as a consumer sees it: installs BUILD into a temporary prefix, checks
# that the public headers stand alone and pull in none of libcefm's dependencies, builds
# examples/cpp against the prefix with find_package(cefm), and requires the example's labels
# to equal the installed CLI's on real meshes (OFF triangles, OFF polygons, GLB). With PYTHON
# (the interpreter the Python package was built for), also imports the package installed in
# P/lib/python3/dist-packages, from there alone, and requires its labels to equal the CLI's.
# Usage: test_install.sh BUILD_DIR SOURCE_DIR DATA_DIR CXX [PYTHON]
set -euo pipefail
build=$1 source=$2 data=$3 cxx=$4 python=${5:-}
work=$(mktemp -d /tmp/cefm-install.XXXXXX)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
fail() { echo "test_install: $*" >&2; exit 1; }
# shellcheck source=../require.sh
. "$source/tests/require.sh"

cmake --install "$build" --prefix "$prefix" > "$work/install.log"
for f in include/cefm/cefm.h include/cefm/version.h lib/cmake/cefm/cefmConfig.cmake \
         lib/cmake/cefm/cefmConfigVersion.cmake lib/cmake/cefm/cefmTargets.cmake bin/cefm; do
  [ -e "$prefix/$f" ] || fail "$f was not installed"
done
[ "$(ls "$prefix/include")" = cefm ] || fail "headers other than include/cefm were installed"
ls "$prefix"/lib/libcefm.* > /dev/null || fail "libcefm was not installed"

# Every public header compiles on its own, and none includes Eigen, Embree, CGAL, oneTBB or Boost.
for h in "$prefix"/include/cefm/*.h; do
  if ! "$cxx" -std=c++17 -fsyntax-only -H -I"$prefix/include" -x c++ "$h" 2> "$work/deps.txt"; then
    cat "$work/deps.txt" >&2
    fail "$(basename "$h") does not compile on its own"
  fi
  if grep -E -i '(eigen3|embree|/CGAL/|/tbb/|oneapi|/boost/)' "$work/deps.txt" >&2; then
    fail "$(basename "$h") includes a header of a private dependency"
  fi
done

cmake -S "$source/examples/cpp" -B "$work/examples" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" > "$work/configure.log" \
  || { cat "$work/configure.log" >&2; fail "examples/cpp does not configure against the prefix"; }
start=$(date +%s.%N)
cmake --build "$work/examples" -j 2 > "$work/build.log" \
  || { cat "$work/build.log" >&2; fail "examples/cpp does not build against the prefix"; }
echo "test_install: examples/cpp built against the prefix in" \
  "$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }') s"

meshes=("$source/tests/bad_inputs/cube_quads.off")
for m in "$data/psb/off/1.off" "$data/psb/off/61.off" "$data/gltf/Duck.glb"; do
  if [ -f "$m" ]; then
    meshes+=("$m")
  elif cefm_in_ci; then
    fail "$m is missing (CI needs the test data, CEFM_DATA_DIR)"
  else
    echo "test_install: $m absent, not compared"
  fi
done
for m in "${meshes[@]}"; do
  env -u LD_LIBRARY_PATH "$work/examples/segment_file" "$m" "$work/example.seg" 2> /dev/null
  env -u LD_LIBRARY_PATH "$prefix/bin/cefm" segment "$m" -o "$work/cli.seg" 2> /dev/null
  cmp "$work/example.seg" "$work/cli.seg" || fail "$m: the example's labels differ from the CLI's"
  echo "test_install: $(basename "$m"): $(wc -l < "$work/cli.seg") labels, equal to the CLI's"
done

# Errors keep the CLI's exit codes.
set +e
"$work/examples/segment_file" "$work/no_such_mesh.off" 2> /dev/null; rc=$?
set -e
[ "$rc" = 4 ] || fail "a missing mesh gave exit code $rc, not 4"

# The array example: a mesh from column-major arrays, segmented into its three parts.
out=$("$work/examples/segment_arrays" 2> /dev/null)
echo "test_install: segment_arrays: $out"
parts=$(echo "$out" | sed -n 's/.* \([0-9]*\) parts,.*/\1/p')
ri=$(echo "$out" | sed -n 's/.*Rand index \([0-9.e-]*\) .*/\1/p')
[ -n "$parts" ] && [ "$parts" -ge 3 ] || fail "segment_arrays found ${parts:-no} parts, not 3 or more"
awk -v ri="$ri" 'BEGIN { exit !(ri < 0.1) }' || fail "segment_arrays: 1 - RI $ri against the three parts"

# The Python package: found through PYTHONPATH=P/lib/python3/dist-packages only (run from the
# scratch folder, no LD_LIBRARY_PATH: the extension finds P/lib/libcefm by its RPATH).
if [ -n "$python" ]; then
  pkg=$prefix/lib/python3/dist-packages
  for f in cefm/__init__.py cefm/__init__.pyi cefm/py.typed; do
    [ -e "$pkg/$f" ] || fail "$pkg/$f was not installed"
  done
  ls "$pkg"/cefm/_cefm.*.so > /dev/null || fail "the extension cefm._cefm was not installed"
  for m in "${meshes[@]}"; do
    (cd "$work" && env -u LD_LIBRARY_PATH PYTHONPATH="$pkg" PYTHONDONTWRITEBYTECODE=1 \
      "$python" -s - "$m" "$work/python.seg" "$pkg" <<'PY'
import sys

import numpy as np

import cefm

mesh, out, pkg = sys.argv[1:]
assert cefm.__file__.startswith(pkg + "/"), f"cefm imported from {cefm.__file__}"
s = cefm.segment_file(mesh)
V, F = cefm.read_mesh(mesh)
assert np.array_equal(cefm.segment(V, F).labels, s.labels), "arrays and file disagree"
np.savetxt(out, s.face_labels, fmt="%d")
print(f"cefm {cefm.__version__} from {pkg}: {s.parts} parts")
PY
    ) || fail "$m: the installed Python package failed"
    env -u LD_LIBRARY_PATH "$prefix/bin/cefm" segment "$m" -o "$work/cli.seg" 2> /dev/null
    cmp "$work/python.seg" "$work/cli.seg" || fail "$m: the Python package's labels differ from the CLI's"
    echo "test_install: $(basename "$m"): Python labels equal to the CLI's"
  done
elif [ -e "$prefix/lib/python3/dist-packages/cefm" ]; then
  fail "a Python package was installed although none was built"
fi
echo "test_install: ok"
