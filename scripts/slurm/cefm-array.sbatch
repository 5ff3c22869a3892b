#!/usr/bin/env bash
#SBATCH --job-name=cefm-batch
#SBATCH --cpus-per-task=2
#SBATCH --ntasks=1
# One shard of a `cefm batch` run, as one task of a Slurm job array.
#
#   sbatch --array=0-3 cefm-array.sbatch [options] MANIFEST OUT_DIR [-- EXTRA_BATCH_ARGS...]
#
# Task I of an N-task array segments the inputs at positions I, I+N, I+2N, ... of the sorted
# manifest (the shard contract of `cefm batch --shard I/N`), writes OUT_DIR/<stem>.<format>
# and appends its records to OUT_DIR/reports/shard-I.ndjson. Outputs that already exist are
# skipped, so resubmitting the same array after a failure or a time-out finishes the work.
# `submit.sh` beside this file submits the array and the merge job that joins the reports.
#
# Options (each also read from the environment, the option wins):
#   --cefm PATH     cefm binary (CEFM; default: cefm on PATH)
#   --format LIST   comma-separated output formats: seg,ply,obj,glb,json (CEFM_FORMATS; seg)
#   --shards N      shard count N (CEFM_SHARDS; default: the array's task count). Give it when
#                   resubmitting only some tasks, e.g. `--array=2 ... --shards 4`.
#   EXTRA args after `--` (or CEFM_BATCH_ARGS, split on spaces) go to `cefm batch` as given,
#   e.g. `-- --stage initial`.
# Threads: SLURM_CPUS_PER_TASK (from --cpus-per-task), else 1.
set -euo pipefail

usage() {
  sed -n '5,21p' "${BASH_SOURCE[0]}" 2>/dev/null | sed 's/^# \{0,1\}//' >&2
  exit 2
}

cefm=${CEFM:-cefm}
formats=${CEFM_FORMATS:-seg}
shards=${CEFM_SHARDS:-}
positional=()
extra=()
while [ $# -gt 0 ]; do
  case $1 in
    --cefm) cefm=${2:?--cefm needs a path}; shift 2 ;;
    --format) formats=${2:?--format needs a list}; shift 2 ;;
    --shards) shards=${2:?--shards needs a number}; shift 2 ;;
    -h|--help) usage ;;
    --) shift; extra=("$@"); break ;;
    *) positional+=("$1"); shift ;;
  esac
done
[ ${#positional[@]} -eq 2 ] || usage
manifest=${positional[0]}
out=${positional[1]}
if [ -n "${CEFM_BATCH_ARGS:-}" ]; then
  # shellcheck disable=SC2206  # split on spaces by design
  extra=(${CEFM_BATCH_ARGS} "${extra[@]}")
fi

task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task: submit with sbatch --array=0-N}
shard_args=()
if [ -n "$shards" ]; then
  # An explicit count keeps the split fixed when only some tasks are resubmitted.
  shard_args=(--shard "$task/$shards")
fi
# Without --shard, cefm takes I/N from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT.

mkdir -p "$out/reports"
echo "cefm-array: task $task on $(hostname -s), ${SLURM_CPUS_PER_TASK:-1} threads," \
  "manifest $manifest" >&2
exec "$cefm" batch --manifest "$manifest" --out-dir "$out" --format "$formats" \
  --report "$out/reports/shard-$task.ndjson" --skip-existing \
  --threads "${SLURM_CPUS_PER_TASK:-1}" "${shard_args[@]}" "${extra[@]}"
