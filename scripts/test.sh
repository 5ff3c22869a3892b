#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test. Non-zero exit on any failure.
# CTest labels select subsets: CEFM_TEST_LABELS=unit scripts/test.sh runs only unit tests.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" "$@"
build=${CEFM_BUILD_DIR:-$root/build}
args=(--test-dir "$build" --output-on-failure -j "${CEFM_JOBS:-$(nproc)}" --timeout 1200)
if [ -n "${CEFM_TEST_LABELS:-}" ]; then args+=(-L "$CEFM_TEST_LABELS"); fi
if [ -n "${CEFM_TEST_EXCLUDE:-}" ]; then args+=(-LE "$CEFM_TEST_EXCLUDE"); fi
ctest "${args[@]}"
