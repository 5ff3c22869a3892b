#!/usr/bin/env bash
# The wheel as a pip user gets it: `pip wheel` on the checkout (setup.py, reusing BUILD_DIR
# through CEFM_CMAKE_BUILD_DIR instead of building the library again), its metadata version
# equal to CMake's, its files (the extension with libcefm beside it, RPATH $ORIGIN, the
# add-on's module), then installed into a fresh virtual environment that sees Debian's numpy,
# imported from there alone with labels equal to the CLI's, and `pip uninstall` leaving no
# file of it behind.
# Usage: test_wheel.sh BUILD_DIR SOURCE_DIR DATA_DIR VERSION PYTHON
set -euo pipefail
build=$1 source=$2 data=$3 version=$4 python=$5
fail() { echo "test_wheel: $*" >&2; exit 1; }
# shellcheck source=../require.sh
. "$source/tests/require.sh"
say() { echo "test_wheel: $* ($(( $(date +%s) - start )) s)"; }
start=$(date +%s)

"$python" -c 'import ensurepip, venv' 2> /dev/null ||
  cefm_missing "$python -m venv with pip (Debian package python3-venv)"
"$python" -m pip --version > /dev/null 2>&1 || cefm_missing "$python -m pip (Debian package python3-pip)"
"$python" -c 'import setuptools, wheel, pybind11' 2> /dev/null ||
  cefm_missing "setuptools, wheel, pybind11 (Debian packages python3-setuptools, python3-wheel, python3-pybind11)"
mesh=$data/psb/off/1.off
if [ ! -f "$mesh" ]; then
  cefm_in_ci && fail "$mesh is missing (CI needs the test data, CEFM_DATA_DIR)"
  echo "test_wheel: $mesh absent, comparing on the repository's cube"
  mesh=$source/tests/bad_inputs/cube_quads.off
fi

work=$(mktemp -d /tmp/cefm-wheel.XXXXXX)
trap 'rm -rf "$work"' EXIT
# pip as it comes, whatever the caller's configuration; no index: nothing is downloaded.
while read -r v; do unset "$v"; done < <(compgen -e | grep '^PIP_' || true)
export PIP_CONFIG_FILE=/dev/null PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1 PIP_NO_INDEX=1
unset PYTHONPATH PYTHONDONTWRITEBYTECODE LD_LIBRARY_PATH

# The wheel, from the checkout, over the build tree the other tests use.
# setuptools' own tree is made anew: it would carry files of an older package into the wheel.
rm -rf "$build/wheel"
if ! CEFM_CMAKE_BUILD_DIR=$build "$python" -m pip wheel --no-build-isolation --no-deps \
     --no-cache-dir -w "$work/dist" "$source" > "$work/wheel.log" 2>&1; then
  cat "$work/wheel.log" >&2
  fail "pip wheel failed"
fi
wheels=("$work"/dist/*.whl)
[ ${#wheels[@]} = 1 ] || fail "pip wheel wrote ${#wheels[@]} wheels: ${wheels[*]}"
whl=${wheels[0]}
say "built $(basename "$whl"), $(du -k "$whl" | cut -f1) KiB"

# Its name, metadata and files.
"$python" - "$whl" "$version" <<'PY' || fail "the wheel's contents are wrong"
import ast
import email.parser
import os
import sys
import sysconfig
import zipfile

whl, version = sys.argv[1:]
name = os.path.basename(whl)
assert name.startswith(f"cefm-{version}-"), f"{name} does not carry CMake's version {version}"
z = zipfile.ZipFile(whl)
files = set(z.namelist())
info = f"cefm-{version}.dist-info"
meta = email.parser.Parser().parsestr(z.read(f"{info}/METADATA").decode())
assert meta["Name"] == "cefm", meta["Name"]
assert meta["Version"] == version, f"metadata version {meta['Version']}, CMake's {version}"
assert "numpy" in (meta.get_all("Requires-Dist") or []), meta.get_all("Requires-Dist")
ext = "cefm/_cefm" + sysconfig.get_config_var("EXT_SUFFIX")
want = {"cefm/__init__.py", "cefm/_api.py", "cefm/__init__.pyi", "cefm/py.typed", ext,
        "cefm_blender/__init__.py", "cefm_blender/locate.py", "cefm_blender/operators.py"}
assert want <= files, f"missing from the wheel: {sorted(want - files)}"
libs = [f for f in files if f.startswith("cefm/libcefm.so.")]
assert len(libs) == 1, f"libcefm in the wheel: {libs}"
for f in files:
    top = f.split("/")[0]
    assert top in ("cefm", "cefm_blender", info), f"{f}: outside the package"
    assert "__pycache__" not in f and not f.endswith(".pyc"), f"{f}: a byte-compiled file"
    assert "install_paths" not in f, f"{f}: written by cmake --install, not for a wheel"
blender = ast.literal_eval(next(
    n.value for n in ast.parse(z.read("cefm_blender/__init__.py")).body
    if isinstance(n, ast.Assign) and n.targets[0].id == "bl_info"))
assert ".".join(map(str, blender["version"])) == version, f"bl_info {blender['version']}"
print(f"test_wheel: {len(files)} files, version {version} in name, METADATA and bl_info; {libs[0]}")
PY
ext_name=$("$python" -c 'import sysconfig; print("_cefm" + sysconfig.get_config_var("EXT_SUFFIX"))')

# A fresh virtual environment that sees Debian's packages (numpy), the recipe of README.md.
"$python" -m venv --system-site-packages "$work/venv"
venv_python=$work/venv/bin/python
"$venv_python" -m pip install --no-cache-dir "$whl" > "$work/install.log" 2>&1 ||
  { cat "$work/install.log" >&2; fail "pip install of the wheel into the venv failed"; }
site=$("$venv_python" -c 'import sysconfig; print(sysconfig.get_path("platlib"))')
[[ $site == "$work/venv/"* ]] || fail "the venv's site-packages is $site"
say "installed into a fresh venv"

# The extension's RUNPATH starts at its own folder, and every library it or libcefm needs is
# the wheel's libcefm or one of the system's.
readelf -d "$site/cefm/$ext_name" > "$work/dynamic.txt"
grep -q 'R.*PATH.*\[\$ORIGIN[]:]' "$work/dynamic.txt" ||
  { cat "$work/dynamic.txt" >&2; fail "the extension's RUNPATH does not start with \$ORIGIN"; }
for f in "$site/cefm/$ext_name" "$site"/cefm/libcefm.so.*; do
  ldd "$f" > "$work/ldd.txt"
  if grep 'not found' "$work/ldd.txt" >&2; then fail "$(basename "$f"): libraries not found"; fi
  while read -r lib _ path _; do
    case "$lib" in linux-vdso.so.*) continue ;; esac
    case "$lib:$path" in
      libcefm.so.*:"$site"/cefm/libcefm.so.*) ;;
      libcefm.so.*:*) fail "$(basename "$f") loads $lib from $path, not the wheel's" ;;
      *:/lib/* | *:/usr/lib/* | /lib64/*) ;;
      *) fail "$(basename "$f") loads $lib from $path, neither the wheel nor the system" ;;
    esac
  done < "$work/ldd.txt"
done

# Imported from the venv alone (a scratch folder, no PYTHONPATH): labels equal to the CLI's.
(cd "$work" && "$venv_python" - "$mesh" "$work/wheel.seg" "$site" "$version" <<'PY'
import importlib.metadata
import sys

import numpy as np

import cefm
import cefm_blender
from cefm_blender import locate

mesh, out, site, version = sys.argv[1:]
assert cefm.__file__ == f"{site}/cefm/__init__.py", f"cefm imported from {cefm.__file__}"
assert cefm._cefm.__file__.startswith(f"{site}/cefm/"), cefm._cefm.__file__
assert cefm.__version__ == version, f"cefm.__version__ {cefm.__version__}, CMake's {version}"
assert importlib.metadata.version("cefm") == version, importlib.metadata.version("cefm")
assert cefm_blender.__file__ == f"{site}/cefm_blender/__init__.py", cefm_blender.__file__
assert locate.find() is cefm, locate.error()
s = cefm.segment_file(mesh)
np.savetxt(out, s.face_labels, fmt="%d")
print(f"test_wheel: cefm {cefm.__version__} from the venv: {s.parts} parts")
PY
) || fail "the installed wheel failed"
"$build/cefm" segment "$mesh" -o "$work/cli.seg" 2> /dev/null
cmp "$work/wheel.seg" "$work/cli.seg" || fail "$mesh: the wheel's labels differ from the CLI's"
say "$(basename "$mesh"): $(wc -l < "$work/cli.seg") labels, equal to the CLI's"

# pip uninstall removes every file it installed, the byte-compiled ones included.
"$venv_python" -m pip uninstall -y cefm > "$work/uninstall.log" 2>&1 ||
  { cat "$work/uninstall.log" >&2; fail "pip uninstall cefm failed"; }
left=$(find "$site" -iname '*cefm*')
[ -z "$left" ] || fail "left in the venv after pip uninstall: $left"
(cd "$work" && ! "$venv_python" -c 'import cefm' 2> /dev/null) ||
  fail "cefm still imports after pip uninstall"
say "ok"
