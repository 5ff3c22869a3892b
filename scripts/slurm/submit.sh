#!/usr/bin/env bash
# Submits a sharded `cefm batch` run to Slurm: an N-task job array (cefm-array.sbatch) and a
# merge job (cefm-merge.sbatch) that starts when every array task has ended and joins the shard
# reports into OUT_DIR/report.ndjson. Prints the two job ids.
#
#   scripts/slurm/submit.sh [options] MANIFEST OUT_DIR [-- EXTRA_BATCH_ARGS...]
#
#   -n, --shards N      array tasks (default 4)
#   -c, --cpus N        CPUs per task, used as cefm's --threads (default 2)
#   --throttle K        run at most K tasks at once (--array=0-(N-1)%K)
#   --cefm PATH         cefm binary (default: $CEFM, else cefm on PATH)
#   --format LIST       output formats, comma-separated (default seg)
#   --partition P       Slurm partition; --time T and --mem M likewise go to every job
#   --sbatch-arg ARG    any other sbatch option for both jobs (repeatable)
#   --wait              wait for the merge job; exit 0 only if every input has an ok record
#
# Outputs: OUT_DIR/<stem>.<format>, OUT_DIR/reports/shard-I.ndjson, OUT_DIR/report.ndjson and
# the jobs' logs in OUT_DIR/logs/. Submitting the same command again after a failure skips the
# outputs that exist and redoes the rest.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

usage() {
  sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

shards=4
cpus=2
throttle=
cefm=${CEFM:-cefm}
formats=seg
wait=0
common=()
positional=()
extra=()
while [ $# -gt 0 ]; do
  case $1 in
    -n|--shards) shards=${2:?}; shift 2 ;;
    -c|--cpus) cpus=${2:?}; shift 2 ;;
    --throttle) throttle=${2:?}; shift 2 ;;
    --cefm) cefm=${2:?}; shift 2 ;;
    --format) formats=${2:?}; shift 2 ;;
    --partition) common+=("--partition=${2:?}"); shift 2 ;;
    --time) common+=("--time=${2:?}"); shift 2 ;;
    --mem) common+=("--mem=${2:?}"); shift 2 ;;
    --sbatch-arg) common+=("${2:?}"); shift 2 ;;
    --wait) wait=1; shift ;;
    -h|--help) usage ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "submit.sh: unknown option $1" >&2; usage ;;
    *) positional+=("$1"); shift ;;
  esac
done
[ ${#positional[@]} -eq 2 ] || usage
case $shards in '' | *[!0-9]* | 0) echo "submit.sh: --shards needs N >= 1" >&2; exit 2 ;; esac
case $cpus in '' | *[!0-9]* | 0) echo "submit.sh: --cpus needs N >= 1" >&2; exit 2 ;; esac
command -v sbatch >/dev/null || { echo "submit.sh: sbatch not found" >&2; exit 2; }

manifest=$(realpath "${positional[0]}")
out=$(realpath -m "${positional[1]}")
if ! resolved=$(command -v "$cefm"); then
  echo "submit.sh: cefm binary '$cefm' not found (give --cefm PATH)" >&2
  exit 2
fi
cefm=$(realpath "$resolved")
mkdir -p "$out/logs" "$out/reports"

# The expected input count, when the manifest lists files only (folders expand inside cefm).
expected=
lines=$(grep -v -e '^[[:space:]]*$' -e '^#' "$manifest" | sed 's/[[:space:]]*$//' | sort -u)
if [ -n "$lines" ]; then
  expected=0
  while IFS= read -r line; do
    if [ -d "$line" ]; then expected=; break; fi
    expected=$((expected + 1))
  done <<< "$lines"
fi

array="0-$((shards - 1))${throttle:+%$throttle}"
array_id=$(sbatch --parsable "${common[@]}" --array="$array" --cpus-per-task="$cpus" \
  --output="$out/logs/cefm-%A_%a.out" \
  "$here/cefm-array.sbatch" --cefm "$cefm" --format "$formats" --shards "$shards" \
  "$manifest" "$out" -- "${extra[@]}")
array_id=${array_id%%;*}
echo "array job $array_id: $shards tasks x $cpus CPUs over $manifest"

merge_args=(--parsable "${common[@]}" --dependency="afterany:$array_id"
  --output="$out/logs/merge-%j.out")
[ "$wait" -eq 1 ] && merge_args+=(--wait)
merge_cmd=(sbatch "${merge_args[@]}" "$here/cefm-merge.sbatch" --cefm "$cefm" "$out"
  ${expected:+"$expected"})
status=0
if [ "$wait" -eq 0 ]; then
  merge_id=$("${merge_cmd[@]}")
  echo "merge job ${merge_id%%;*}: -> $out/report.ndjson"
  exit 0
fi
# sbatch --wait prints the id at once and exits when the job ends: show the id meanwhile.
id_file=$(mktemp)
trap 'rm -f "$id_file"' EXIT
"${merge_cmd[@]}" > "$id_file" &
sbatch_pid=$!
for _ in $(seq 100); do
  [ -s "$id_file" ] && break
  kill -0 "$sbatch_pid" 2>/dev/null || break
  sleep 0.1
done
merge_id=$(head -n 1 "$id_file")
echo "merge job ${merge_id%%;*}: -> $out/report.ndjson (waiting)"
wait "$sbatch_pid" || status=$?
if [ "$status" -eq 0 ]; then
  echo "done: $out/report.ndjson"
else
  echo "merge job ended with status $status; logs in $out/logs" >&2
fi
exit "$status"
