#!/usr/bin/env bash
# The Debian package as apt installs it: `cpack -G DEB` over BUILD_DIR writes
# cefm_VERSION_ARCH.deb; its control fields (Depends from dpkg-shlibdeps: runtime libraries, no
# -dev package) and files (no staging path, no byte-compiled file); `apt-get install` of it,
# then the entry points from the system alone: /usr/bin/cefm with the build tree's labels,
# `import cefm` for /usr/bin/python3 with no PYTHONPATH, the add-on in Debian's Blender, and
# examples/cpp built with find_package(cefm); then `apt-get remove --purge`, after which no
# file of the package (nor a __pycache__) is left. Installs into /usr: root only, CTest runs it
# alone (RUN_SERIAL), and the package is removed however the test ends.
# Usage: test_deb.sh BUILD_DIR SOURCE_DIR DATA_DIR VERSION CXX
set -euo pipefail
build=$1 source=$2 data=$3 version=$4 cxx=$5
fail() { echo "test_deb: $*" >&2; exit 1; }
# shellcheck source=../require.sh
. "$source/tests/require.sh"
say() { echo "test_deb: $* ($(( $(date +%s) - start )) s)"; }
start=$(date +%s)

for tool in cpack:cmake dpkg-deb:dpkg dpkg-shlibdeps:dpkg-dev apt-get:apt file:file; do
  command -v "${tool%%:*}" > /dev/null || cefm_missing "${tool%%:*} (Debian package ${tool#*:})"
done
[ "$(id -u)" = 0 ] || cefm_missing "root, to install the package with apt-get"
[ -f "$build/man/cefm.1.gz" ] || cefm_missing "the man page (help2man, when CMake configured $build)"
python=/usr/bin/python3
pydir=/usr/lib/python3/dist-packages
mesh=$data/psb/off/1.off
if [ ! -f "$mesh" ]; then
  cefm_in_ci && fail "$mesh is missing (CI needs the test data, CEFM_DATA_DIR)"
  echo "test_deb: $mesh absent, comparing on the repository's cube"
  mesh=$source/tests/bad_inputs/cube_quads.off
fi
installed() { dpkg-query -W -f='${Status}' cefm 2> /dev/null | grep -qv 'not-installed'; }
# Another cefm on this machine would be replaced and then removed: that is for its owner to do.
installed && fail "a package cefm is installed already (dpkg -l cefm); remove it first"

work=$(mktemp -d /tmp/cefm-deb.XXXXXX)
export DEBIAN_FRONTEND=noninteractive
apt=(apt-get -y -q -o DPkg::Lock::Timeout=600 -o Dpkg::Use-Pty=0)
cleanup() {
  if installed; then
    echo "test_deb: removing the package"
    "${apt[@]}" remove --purge cefm > "$work/cleanup.log" 2>&1 || cat "$work/cleanup.log" >&2
  fi
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP

# The package, staged and written in the scratch folder, from the tree the other tests use.
(cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/pkg") \
  > "$work/cpack.log" 2>&1 || { cat "$work/cpack.log" >&2; fail "cpack -G DEB failed"; }
deb=$work/pkg/cefm_${version}_$(dpkg --print-architecture).deb
[ -f "$deb" ] || { ls "$work/pkg" >&2; fail "cpack wrote no $(basename "$deb")"; }
say "built $(basename "$deb"), $(du -k "$deb" | cut -f1) KiB"

# Control fields: CMake's version; Depends from dpkg-shlibdeps and the Python hand list.
[ "$(dpkg-deb -f "$deb" Package)" = cefm ] || fail "Package is $(dpkg-deb -f "$deb" Package)"
[ "$(dpkg-deb -f "$deb" Version)" = "$version" ] ||
  fail "Version is $(dpkg-deb -f "$deb" Version), CMake's $version"
depends=$(dpkg-deb -f "$deb" Depends)
echo "test_deb: Depends: $depends"
names=$(echo "$depends" | tr ',|' '\n\n' | sed 's/(.*//; s/ //g' | sort -u)
for d in libc6 libstdc++6 libtbb12 libembree3-3 python3 python3-numpy; do
  echo "$names" | grep -qx "$d" || fail "Depends lacks $d"
done
if echo "$names" | grep -- '-dev$' >&2; then fail "Depends names a -dev package"; fi
# Every shared library an ELF file of the package needs is the package's own libcefm or one
# that a dependency holds.
dpkg-deb -R "$deb" "$work/tree"
multiarch=$(dpkg-architecture -qDEB_HOST_MULTIARCH)
while IFS= read -r -d '' f; do
  case "$(file -b "$f")" in ELF*) ;; *) continue ;; esac
  for lib in $(readelf -d "$f" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
    case "$lib" in libcefm.so.*) continue ;; esac
    owner=$( (dpkg -S "/lib/$multiarch/$lib" || dpkg -S "/usr/lib/$multiarch/$lib") 2> /dev/null |
             head -1 | cut -d: -f1 || true)
    [ -n "$owner" ] || fail "${f#"$work"/tree}: needs $lib, which no installed package holds"
    echo "$names" | grep -qx "$owner" || fail "${f#"$work"/tree} needs $lib of $owner, not in Depends"
  done
done < <(find "$work/tree" -path "$work/tree/DEBIAN" -prune -o -type f -print0)

# Files: everything under /usr, the man page, the add-on linked where Blender looks, no byte
# code, and nothing that names the staging folder (install_paths.py says /usr).
dpkg-deb -c "$deb" > "$work/contents.txt"
paths=$(awk '{ print $6 }' "$work/contents.txt" | sed 's|^\./|/|; s|/$||' | grep -v '^/\?$' || true)
for f in /usr/bin/cefm /usr/include/cefm/cefm.h /usr/include/cefm/version.h \
         /usr/lib/cmake/cefm/cefmConfig.cmake /usr/lib/cmake/cefm/cefmTargets.cmake \
         "$pydir/cefm/__init__.py" "$pydir/cefm/_api.py" "$pydir/cefm/__init__.pyi" \
         "$pydir/cefm/py.typed" \
         /usr/share/cefm/blender/cefm_blender/__init__.py \
         /usr/share/cefm/blender/cefm_blender/install_paths.py \
         /usr/share/cefm/blender/cefm_blender.zip /usr/share/man/man1/cefm.1.gz \
         /usr/share/blender/scripts/addons/cefm_blender; do
  echo "$paths" | grep -qx "$f" || fail "$f is not in the package"
done
echo "$paths" | grep -q "^$pydir/cefm/_cefm\..*\.so$" || fail "the extension is not in the package"
echo "$paths" | grep -q '^/usr/lib/libcefm\.so\.' || fail "libcefm is not in the package"
if echo "$paths" | grep -v '^/usr\(/\|$\)' >&2; then fail "files outside /usr"; fi
if echo "$paths" | grep -E '__pycache__|\.py[co]$' >&2; then fail "byte-compiled files in the package"; fi
grep -q ' \./usr/share/blender/scripts/addons/cefm_blender -> \.\./\.\./\.\./cefm/blender/cefm_blender$' \
  "$work/contents.txt" || fail "the add-on's link into Blender's add-ons is not ../../../cefm/blender/cefm_blender"
expected="PYTHON_DIR = r'$pydir'"
grep -qx "$expected" "$work/tree/usr/share/cefm/blender/cefm_blender/install_paths.py" ||
  fail "install_paths.py: $(cat "$work/tree/usr/share/cefm/blender/cefm_blender/install_paths.py")"
"$python" - "$work/tree/usr/share/cefm/blender/cefm_blender.zip" "$expected" <<'PY' ||
import sys
import zipfile

z = zipfile.ZipFile(sys.argv[1])
assert "cefm_blender/__init__.py" in z.namelist(), z.namelist()
text = z.read("cefm_blender/install_paths.py").decode()
assert sys.argv[2] in text.splitlines(), text
PY
  fail "cefm_blender.zip does not hold the add-on with install_paths.py for /usr"
if grep -rl -e "$work" -e _CPack_Packages "$work/tree" >&2; then fail "files name the staging folder"; fi
for s in postinst prerm; do [ -x "$work/tree/DEBIAN/$s" ] || fail "no $s in the package"; done
grep -q '^libcefm ' "$work/tree/DEBIAN/shlibs" || fail "no shlibs entry for libcefm"

# Installed by apt, as a user would.
"${apt[@]}" install --no-install-recommends "$deb" > "$work/install.log" 2>&1 ||
  { cat "$work/install.log" >&2; fail "apt-get install of the package failed"; }
installed || fail "apt-get install did not install cefm"
dpkg -L cefm > "$work/files.txt"
say "installed: $(wc -l < "$work/files.txt") paths"
ls "$pydir"/cefm/__pycache__/__init__.*.pyc > /dev/null 2>&1 ||
  fail "postinst did not byte-compile the Python package"
ls /usr/share/cefm/blender/cefm_blender/__pycache__/locate.*.pyc > /dev/null 2>&1 ||
  fail "postinst did not byte-compile the Blender add-on"

# The entry points, from the system alone: no PYTHONPATH, no LD_LIBRARY_PATH, PATH=/usr/bin:/bin.
sys_env=(env -i PATH=/usr/bin:/bin HOME="$work" LANG=C.UTF-8)
[ "$("${sys_env[@]}" cefm --version)" = "cefm $version" ] || fail "cefm --version: $(cefm --version)"
(cd "$work" && "${sys_env[@]}" cefm segment "$mesh" -o "$work/deb.seg" 2> /dev/null) ||
  fail "/usr/bin/cefm segment failed"
"$build/cefm" segment "$mesh" -o "$work/build.seg" 2> /dev/null
cmp "$work/deb.seg" "$work/build.seg" || fail "/usr/bin/cefm's labels differ from the build tree's"
loaded=$(ldd /usr/bin/cefm | sed -n 's/^\s*libcefm\.so\.[0-9.]* => \(\S*\) .*/\1/p')
[[ $(readlink -f "$loaded") == /usr/lib/libcefm.so.* ]] ||
  fail "/usr/bin/cefm loads libcefm from ${loaded:-nowhere}, not /usr/lib"
say "/usr/bin/cefm: $(basename "$mesh"), $(wc -l < "$work/deb.seg") labels, equal to the build tree's"
if command -v man > /dev/null; then
  [ "$(man -w cefm)" = /usr/share/man/man1/cefm.1.gz ] || fail "man -w cefm: $(man -w cefm)"
fi
zcat /usr/share/man/man1/cefm.1.gz | grep -q '^\.TH CEFM' || fail "cefm.1.gz is no man page"

(cd "$work" && "${sys_env[@]}" "$python" - "$mesh" "$work/python.seg" "$pydir" "$version" <<'PY'
import sys

import numpy as np

import cefm

mesh, out, pydir, version = sys.argv[1:]
assert cefm.__file__ == f"{pydir}/cefm/__init__.py", f"cefm imported from {cefm.__file__}"
assert cefm.__version__ == version, cefm.__version__
s = cefm.segment_file(mesh)
np.savetxt(out, s.face_labels, fmt="%d")
print(f"test_deb: import cefm {cefm.__version__} from {pydir}: {s.parts} parts")
PY
) || fail "import cefm from the package failed"
cmp "$work/python.seg" "$work/build.seg" || fail "the package's Python labels differ from the CLI's"

# Debian's Blender lists the add-on, enables it, and the add-on finds the package's cefm.
if command -v blender > /dev/null; then
  cat > "$work/blender_check.py" <<'PY'
import sys

import addon_utils
import bpy

found = {m.__name__: m.__file__ for m in addon_utils.modules(refresh=True)}
where = "/usr/share/blender/scripts/addons/cefm_blender/__init__.py"
assert found.get("cefm_blender") == where, f"cefm_blender: {found.get('cefm_blender')}"
addon_utils.enable("cefm_blender", default_set=True, handle_error=None)
assert "cefm_segment" in dir(bpy.ops.object), "the add-on's operators are not registered"
from cefm_blender import locate
cefm = locate.find()
assert cefm is not None, locate.error()
assert cefm.__file__ == "/usr/lib/python3/dist-packages/cefm/__init__.py", cefm.__file__
print("test_deb: Blender", bpy.app.version_string, "enabled cefm_blender, cefm", cefm.__version__)
PY
  (cd "$work" && "${sys_env[@]}" blender -b --factory-startup --python-exit-code 1 \
     --python "$work/blender_check.py" > "$work/blender.log" 2>&1) ||
    { cat "$work/blender.log" >&2; fail "Debian's Blender does not run the package's add-on"; }
  grep '^test_deb:' "$work/blender.log"
else
  cefm_in_ci && fail "blender is missing (Debian package blender)"
  echo "test_deb: no blender, the add-on's link not tried in it"
fi

# A CMake consumer finds the package by find_package(cefm) alone and gets the CLI's labels.
cmake -S "$source/examples/cpp" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER="$cxx" > "$work/configure.log" 2>&1 ||
  { cat "$work/configure.log" >&2; fail "examples/cpp does not configure against the package"; }
found=$(sed -n 's/^cefm_DIR:PATH=//p' "$work/consumer/CMakeCache.txt")
[ "$found" = /usr/lib/cmake/cefm ] || fail "find_package(cefm) found $found, not /usr/lib/cmake/cefm"
cmake --build "$work/consumer" -j 2 > "$work/build.log" 2>&1 ||
  { cat "$work/build.log" >&2; fail "examples/cpp does not build against the package"; }
"${sys_env[@]}" "$work/consumer/segment_file" "$mesh" "$work/consumer.seg" 2> /dev/null ||
  fail "examples/cpp's segment_file failed"
cmp "$work/consumer.seg" "$work/build.seg" || fail "the consumer's labels differ from the CLI's"
say "examples/cpp: find_package(cefm) from /usr/lib/cmake/cefm, labels equal to the CLI's"

# A cache written after installation, as another Python version (or Blender) would write it:
# removal must take it too.
touch "$pydir/cefm/__pycache__/__init__.cpython-399.pyc" \
      /usr/share/cefm/blender/cefm_blender/__pycache__/ui.cpython-399.pyc

"${apt[@]}" remove --purge cefm > "$work/remove.log" 2>&1 ||
  { cat "$work/remove.log" >&2; fail "apt-get remove --purge cefm failed"; }
installed && fail "cefm is still installed after apt-get remove --purge"
dpkg-query -W cefm > /dev/null 2>&1 && fail "dpkg still knows cefm after purge"
# Every path the package listed is gone, but for folders other packages own too (/usr/bin).
while IFS= read -r p; do
  [ -e "$p" ] || [ -L "$p" ] || continue
  { [ -d "$p" ] && [ ! -L "$p" ] && dpkg -S "$p" > /dev/null 2>&1; } ||
    fail "$p is left after apt-get remove --purge"
done < "$work/files.txt"
for d in "$pydir/cefm" /usr/share/cefm /usr/include/cefm /usr/lib/cmake/cefm \
         /usr/share/blender/scripts/addons/cefm_blender; do
  [ ! -e "$d" ] && [ ! -L "$d" ] || fail "$d is left after apt-get remove --purge: $(ls -A "$d")"
done
say "removed and purged: none of its $(wc -l < "$work/files.txt") paths left; ok"
