#!/usr/bin/env bash
#SBATCH --job-name=cefm-merge
#SBATCH --cpus-per-task=1
#SBATCH --ntasks=1
# Joins the shard reports of a `cefm-array.sbatch` run into OUT_DIR/report.ndjson.
#
#   sbatch --dependency=afterany:ARRAY_JOB_ID cefm-merge.sbatch [--cefm PATH] OUT_DIR [EXPECTED]
#
# Runs `cefm report merge OUT_DIR/reports/shard-*.ndjson -o OUT_DIR/report.ndjson` (the last
# record of each input wins, so reports of a resubmitted array merge cleanly). Exits 1 when a
# record says failed, or when EXPECTED is given and fewer inputs than that have a record (a
# shard that died before finishing), so `sbatch --wait` on this job tells the run's outcome.
set -euo pipefail

cefm=${CEFM:-cefm}
if [ "${1:-}" = "--cefm" ]; then
  cefm=${2:?--cefm needs a path}
  shift 2
fi
out=${1:?usage: cefm-merge.sbatch [--cefm PATH] OUT_DIR [EXPECTED]}
expected=${2:-}

shopt -s nullglob
reports=("$out"/reports/shard-*.ndjson)
if [ ${#reports[@]} -eq 0 ]; then
  echo "cefm-merge: no shard reports in $out/reports" >&2
  exit 1
fi
status=0
"$cefm" report merge "${reports[@]}" -o "$out/report.ndjson" || status=$?
records=$(grep -c . "$out/report.ndjson" || true)
echo "cefm-merge: ${#reports[@]} shard reports, $records inputs -> $out/report.ndjson" >&2
if [ -n "$expected" ] && [ "$records" -lt "$expected" ]; then
  echo "cefm-merge: expected $expected inputs, $((expected - records)) have no record" >&2
  [ "$status" -ne 0 ] || status=1
fi
exit "$status"
