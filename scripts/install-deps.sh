#!/usr/bin/env bash
# Installs, with apt-get, the Debian 12 packages cefm builds and tests with. Idempotent: when
# everything is present it only checks and returns.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libtbb-dev libeigen3-dev libembree-dev libcgal-dev libgmp-dev libmpfr-dev
  libboost-graph-dev libtinygltf-dev libcli11-dev nlohmann-json3-dev libfmt-dev libstb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # The Python package (for Debian's /usr/bin/python3): bindings, arrays, its tests, and the
  # meshio example.
  pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest python3-meshio
  # cefm.batch(executor=...) on a Dask cluster, and its test on a LocalCluster.
  python3-distributed
  # Data: CGAL's example meshes (the demo's default input) and assimp's test models.
  libcgal-demo assimp-testmodels
  # Tests: the Khronos glTF-Validator runs on Node.js; libFuzzer comes with clang. The
  # pages of `cefm view` embed three.js (npm) and are tested in headless Chromium.
  nodejs npm clang libclang-rt-14-dev chromium
  # The Blender add-on's tests: Debian's Blender (3.4, on Debian's Python 3.11), headless and,
  # for the window test, under a virtual X server.
  blender xvfb xauth
  # Benchmarks: peak memory by /usr/bin/time, summaries by jq.
  time jq
  # Clusters: the Slurm job-array test runs a private one-node cluster; GNU parallel is the
  # single-machine alternative in scripts/parallel-batch.sh.
  slurm-wlm munge parallel
  # Scripts: the Slurm test's report checks and scripts/update-quality-baseline.py.
  python3
  # Packages (tests/package): the wheel (pyproject.toml, setup.py) with Debian's setuptools and
  # pip into a venv; the .deb by CPack, whose Depends come from dpkg-shlibdeps (dpkg-dev, and
  # file to find the ELF files), with the man page by help2man.
  python3-setuptools python3-wheel python3-pip python3-venv dpkg-dev file help2man
)

missing=()
for p in "${packages[@]}"; do
  # A command already on PATH (e.g. a Node.js installed outside Debian) counts as present.
  case "$p" in nodejs) command -v node >/dev/null && continue ;; npm) command -v npm >/dev/null && continue ;; esac
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
root=$(cd "$(dirname "$0")/.." && pwd)
node_modules() {
  # The glTF validator, three.js (built into `cefm view`) and puppeteer-core (the browser
  # test), pinned by package-lock.json.
  local m
  for m in gltf-validator three puppeteer-core; do
    if [ -f "$root/package-lock.json" ] && [ ! -f "$root/node_modules/$m/package.json" ]; then
      (cd "$root" && npm ci --no-audit --no-fund --loglevel=error)
      return
    fi
  done
}
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  node_modules
  exit 0
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
node_modules
