#!/usr/bin/env bash
# Configures and builds cefm (Release, warnings as errors) into build/ (or $CEFM_BUILD_DIR):
# the CLI is build/cefm, the benchmarks build/cefm_bench, the Python package build/python/cefm
# (PYTHONPATH=build/python /usr/bin/python3 imports it). Extra arguments go to CMake's
# configure step, e.g. scripts/build.sh -DCEFM_SANITIZE=ON.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${CEFM_BUILD_DIR:-$root/build}
jobs=${CEFM_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCEFM_WERROR=ON "$@"
cmake --build "$build" -j "$jobs"
