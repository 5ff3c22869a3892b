#!/usr/bin/env bash
# The rule of tests/require.sh, and tests/slurm/test_slurm.sh's use of it, checked without a
# Slurm cluster: a missing requirement skips (exit 77) outside CI and fails (exit 1) when CI
# is set; a Slurm daemon that does not start is a failure, in CI or not.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/cefm-require.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# expect CODE DESCRIPTION COMMAND...: runs COMMAND, output in $tmp/out, and checks its exit.
expect() {
  local want=$1 what=$2 rc
  shift 2
  "$@" > "$tmp/out" 2>&1
  rc=$?
  [ "$rc" = "$want" ] || { cat "$tmp/out"; fail "$what: exit $rc, not $want"; }
  echo "ok: $what (exit $rc)"
}

for ci in "" 0 false; do
  expect 77 "cefm_missing with CI='$ci'" \
    env CI="$ci" bash -c ". '$here/require.sh'; cefm_missing something; exit 3"
done
for ci in true 1; do
  expect 1 "cefm_missing with CI='$ci'" \
    env CI="$ci" bash -c ". '$here/require.sh'; cefm_missing something; exit 3"
done
grep -q "^FAIL: something (required when CI is set)$" "$tmp/out" || fail "no FAIL line"

# The Slurm test without its data: skipped outside CI, failed in CI (whether Slurm is here
# or not, both are missing requirements).
expect 77 "test_slurm.sh without data" \
  env -u CI bash "$here/slurm/test_slurm.sh" /bin/true "$tmp/no-data"
expect 1 "test_slurm.sh without data, CI=true" \
  env CI=true bash "$here/slurm/test_slurm.sh" /bin/true "$tmp/no-data"

# Slurm "installed" (commands that do nothing) with data present: munged never writes its
# pid file, which is a failure and not a skip, in CI or not.
mkdir -p "$tmp/bin" "$tmp/data/psb/off"
for tool in sbatch sinfo squeue scontrol slurmctld slurmd munged; do
  printf '#!/bin/sh\nexit 0\n' > "$tmp/bin/$tool"
  chmod +x "$tmp/bin/$tool"
done
for i in $(seq 76); do : > "$tmp/data/psb/off/$i.off"; done
expect 1 "test_slurm.sh with a munged that does not start" \
  env -u CI PATH="$tmp/bin:$PATH" bash "$here/slurm/test_slurm.sh" /bin/true "$tmp/data"
grep -q "^FAIL: munged did not start$" "$tmp/out" || { cat "$tmp/out"; fail "no FAIL line"; }
echo "PASS"
