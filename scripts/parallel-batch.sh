#!/usr/bin/env bash
# A sharded `cefm batch` run without a scheduler: N shards run as N processes (GNU parallel,
# else xargs -P), then their reports are merged into OUT_DIR/report.ndjson. The same shard
# contract as the Slurm array and the Kubernetes Indexed Job, so the outputs are the same.
#
#   scripts/parallel-batch.sh [-n SHARDS] [-j JOBS] [-t THREADS] [--cefm PATH] [--format LIST]
#                             MANIFEST OUT_DIR [-- EXTRA_BATCH_ARGS...]
#
#   -n SHARDS   shards (default 4); -j JOBS: shards at once (default: cores / THREADS)
#   -t THREADS  threads per shard (default 1)
#
# The core of it, for use across machines with GNU parallel's --sshloginfile (a shared
# folder for OUT_DIR):
#   parallel -j 2 cefm batch --manifest M --out-dir D --shard {}/4 --threads 1 --skip-existing \
#     --report D/reports/shard-{}.ndjson ::: $(seq 0 3)
#   cefm report merge D/reports/shard-*.ndjson -o D/report.ndjson
# Exits 0 when every input has an ok record.
set -euo pipefail

shards=4
jobs=
threads=1
cefm=${CEFM:-cefm}
formats=seg
positional=()
extra=()
while [ $# -gt 0 ]; do
  case $1 in
    -n|--shards) shards=${2:?}; shift 2 ;;
    -j|--jobs) jobs=${2:?}; shift 2 ;;
    -t|--threads) threads=${2:?}; shift 2 ;;
    --cefm) cefm=${2:?}; shift 2 ;;
    --format) formats=${2:?}; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "parallel-batch.sh: unknown option $1" >&2; exit 2 ;;
    *) positional+=("$1"); shift ;;
  esac
done
[ ${#positional[@]} -eq 2 ] || { sed -n '6,7p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
for v in "$shards" "$threads" ${jobs:+"$jobs"}; do
  case $v in '' | *[!0-9]* | 0) echo "parallel-batch.sh: counts must be >= 1" >&2; exit 2 ;; esac
done
[ -n "$jobs" ] || jobs=$(( $(nproc) / threads > 0 ? $(nproc) / threads : 1 ))
manifest=${positional[0]}
out=${positional[1]}
mkdir -p "$out/reports"

# One shard: cefm batch --shard I/N, its report in OUT_DIR/reports/shard-I.ndjson.
shard_cmd=("$cefm" batch --manifest "$manifest" --out-dir "$out" --format "$formats"
  --threads "$threads" --skip-existing --quiet "${extra[@]}")
status=0
if command -v parallel >/dev/null 2>&1; then
  parallel --will-cite -j "$jobs" --halt never "${shard_cmd[@]}" --shard "{}/$shards" \
    --report "$out/reports/shard-{}.ndjson" ::: $(seq 0 $((shards - 1))) || status=$?
else
  # xargs -P: the same, with the shard index as the script's $1.
  seq 0 $((shards - 1)) | SHARDS=$shards OUT=$out xargs -P "$jobs" -I{} bash -c \
    '"$@" --shard "$0/$SHARDS" --report "$OUT/reports/shard-$0.ndjson"' {} \
    "${shard_cmd[@]}" || status=$?
fi
merge_status=0
"$cefm" report merge "$out"/reports/shard-*.ndjson -o "$out/report.ndjson" || merge_status=$?
[ "$status" -eq 0 ] || echo "parallel-batch.sh: some shards failed (status $status)" >&2
[ "$merge_status" -eq 0 ] && [ "$status" -eq 0 ]
