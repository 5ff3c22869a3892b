#!/usr/bin/env bash
# End-to-end test of scripts/slurm/: starts a private one-node Slurm cluster (munged, slurmctld,
# slurmd, everything under a temporary folder, ports chosen free), submits the job array over
# the 76 PSB development meshes in 4 shards with submit.sh --wait, and checks that the labels
# equal a single-process `cefm batch` run byte for byte and that the merged report holds 76 ok
# records; then that resubmitting skips what exists, and that a missing mesh fails its shard
# while the merge still records it and exits non-zero. Stops every daemon it started. Exits 77
# (skipped) only where Slurm or munge is not installed or the PSB data is absent, and never
# under CI (tests/require.sh); a cluster that does not start is a failure.
#
#   tests/slurm/test_slurm.sh CEFM_BINARY DATA_DIR
set -uo pipefail

fail() { echo "FAIL: $*"; exit 1; }
# shellcheck source=../require.sh
. "$(dirname "${BASH_SOURCE[0]}")/../require.sh"

cefm=${1:?usage: test_slurm.sh CEFM_BINARY DATA_DIR}
data=${2:?usage: test_slurm.sh CEFM_BINARY DATA_DIR}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
shards=4

for tool in sbatch sinfo squeue scontrol slurmctld slurmd munged; do
  command -v "$tool" >/dev/null 2>&1 ||
    cefm_missing "$tool not found (install Debian's slurm-wlm and munge packages)"
done
command -v python3 >/dev/null 2>&1 || fail "python3 not found (scripts/install-deps.sh installs it)"
[ -x "$cefm" ] || fail "cefm binary $cefm is not executable"
meshes=("$data"/psb/off/*.off)
[ -f "${meshes[0]}" ] || cefm_missing "PSB data not found in $data/psb/off"
[ "${#meshes[@]}" -eq 76 ] || fail "expected 76 PSB meshes in $data/psb/off, found ${#meshes[@]}"

tmp=$(mktemp -d "${TMPDIR:-/tmp}/cefm-slurm.XXXXXX")
chmod 755 "$tmp"

# Stops this cluster's processes: the daemons named by the pid files in $tmp (newest first)
# and any slurmstepd whose environment points at this cluster's slurm.conf.
stop_daemons() {
  local file pid alive pids=()
  for file in "$@"; do
    [ -s "$file" ] || continue
    pid=$(cat "$file")
    kill -TERM "$pid" 2>/dev/null && pids+=("$pid")
  done
  for _ in $(seq 100); do
    alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" -eq 0 ] && return 0
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
}
stop_cluster() {
  local pid
  stop_daemons "$tmp/run/slurmd.pid" "$tmp/run/slurmctld.pid"
  stop_daemons "$tmp/munge/munged.pid"
  for pid in $(pgrep -x slurmstepd 2>/dev/null); do
    if tr '\0' '\n' < "/proc/$pid/environ" 2>/dev/null | grep -qx "SLURM_CONF=$tmp/slurm.conf"; then
      kill -KILL "$pid" 2>/dev/null || true
    fi
  done
}

# If this script is killed outright (SIGKILL, e.g. a test runner's time-out), its EXIT trap
# does not run: a watchdog child then stops the cluster and removes $tmp.
watchdog_pid=
start_watchdog() {
  local parent=$$
  (
    trap '' INT TERM
    while kill -0 "$parent" 2>/dev/null; do sleep 2; done
    stop_cluster
    rm -rf "$tmp"
  ) < /dev/null > /dev/null 2>&1 &
  watchdog_pid=$!
  disown "$watchdog_pid"
}

cleanup() {
  if [ -n "$watchdog_pid" ]; then kill -KILL "$watchdog_pid" 2>/dev/null || true; fi
  stop_cluster
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
start_watchdog

show_logs() {
  local f
  for f in "$tmp"/log/*.log; do
    [ -f "$f" ] || continue
    echo "---- $f (last 30 lines)"
    tail -n 30 "$f"
  done
}

# Waits for a daemon to write its pid file; prints the pid.
wait_pid_file() {
  local file=$1
  for _ in $(seq 100); do
    if [ -s "$file" ]; then
      cat "$file"
      return 0
    fi
    sleep 0.1
  done
  return 1
}

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0))
print(s.getsockname()[1])'
}

mkdir -p "$tmp/munge" "$tmp/log" "$tmp/spool/ctld" "$tmp/spool/d" "$tmp/run" "$tmp/out"

# --- munge: a private daemon with its own key and socket --------------------------------------
# The key is created here, never in /etc/munge, so nothing outside $tmp changes.
if command -v mungekey >/dev/null 2>&1; then
  mungekey --create --keyfile="$tmp/munge/munge.key" >/dev/null 2>&1 ||
    dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1 count=1024 status=none
else
  dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1 count=1024 status=none
fi
chmod 700 "$tmp/munge"
chmod 400 "$tmp/munge/munge.key"
socket=$tmp/munge/munge.socket
munged --force --socket="$socket" --key-file="$tmp/munge/munge.key" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/munge.seed" > "$tmp/log/munged.out" 2>&1
if ! munged_pid=$(wait_pid_file "$tmp/munge/munged.pid"); then
  cat "$tmp/log/munged.out"
  show_logs
  fail "munged did not start"
fi
echo "munged pid $munged_pid, socket $socket"

# --- slurm.conf for one node on this machine ---------------------------------------------------
node=$(hostname -s 2>/dev/null || echo localhost)
cpus=$(nproc)
ctld_port=$(free_port)
d_port=$(free_port)
while [ "$d_port" = "$ctld_port" ]; do d_port=$(free_port); done
conf=$tmp/slurm.conf
cat > "$conf" <<EOF
ClusterName=cefmtest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MailProg=/bin/true
PlugStackConfig=$tmp/plugstack.conf
StateSaveLocation=$tmp/spool/ctld
SlurmdSpoolDir=$tmp/spool/d
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
SlurmctldTimeout=30
SlurmdTimeout=60
InactiveLimit=0
MinJobAge=300
KillWait=5
Waittime=0
NodeName=$node NodeAddr=127.0.0.1 NodeHostname=$node CPUs=$cpus RealMemory=1024 State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
: > "$tmp/plugstack.conf"
export SLURM_CONF=$conf

# --- slurmctld and slurmd ----------------------------------------------------------------------
slurmctld -f "$conf" -i > "$tmp/log/slurmctld.out" 2>&1
if ! ctld_pid=$(wait_pid_file "$tmp/run/slurmctld.pid"); then
  cat "$tmp/log/slurmctld.out"
  show_logs
  fail "slurmctld did not start"
fi
slurmd -f "$conf" -N "$node" > "$tmp/log/slurmd.out" 2>&1
if ! d_pid=$(wait_pid_file "$tmp/run/slurmd.pid"); then
  cat "$tmp/log/slurmd.out"
  show_logs
  fail "slurmd did not start"
fi
echo "slurmctld pid $ctld_pid, slurmd pid $d_pid, node $node, $cpus CPUs," \
  "ports $ctld_port/$d_port"

state=
for _ in $(seq 60); do
  state=$(sinfo -h -N -n "$node" -o '%t' 2>/dev/null | head -n 1)
  [ "$state" = "idle" ] && break
  sleep 0.5
done
if [ "$state" != "idle" ]; then
  sinfo -N -l 2>&1 || true
  show_logs
  fail "the Slurm node did not become idle in 30 s (state '${state:-none}')"
fi
echo "Slurm node $node idle"

# --- the array run and the single-process run --------------------------------------------------
manifest=$tmp/manifest.txt
printf '%s\n' "${meshes[@]}" > "$manifest"
a=$tmp/out/slurm
b=$tmp/out/single

start=$SECONDS
# Bounded, so a job that never runs ends the test (the cluster is stopped on exit).
if ! timeout 600 bash "$root/scripts/slurm/submit.sh" --shards "$shards" --cpus 1 \
  --cefm "$cefm" --wait --time 20 "$manifest" "$a"; then
  for f in "$a"/logs/*; do echo "---- $f"; tail -n 20 "$f"; done
  squeue 2>&1 || true
  show_logs
  fail "the Slurm array or its merge job failed"
fi
echo "array + merge: $((SECONDS - start)) s"

start=$SECONDS
"$cefm" batch --manifest "$manifest" --out-dir "$b" --threads 2 --quiet ||
  fail "single-process cefm batch failed"
echo "single process: $((SECONDS - start)) s"

# Each shard wrote its own report and ran as its own task.
for ((i = 0; i < shards; i++)); do
  [ -s "$a/reports/shard-$i.ndjson" ] || fail "no report from array task $i"
done
shard_lines=$(cat "$a"/reports/shard-*.ndjson | grep -c .)
[ "$shard_lines" -eq 76 ] || fail "the shard reports hold $shard_lines records, not 76"

differ=0
for m in "${meshes[@]}"; do
  stem=$(basename "$m" .off)
  [ -f "$a/$stem.seg" ] || { echo "missing from the array run: $stem.seg"; differ=1; continue; }
  [ -f "$b/$stem.seg" ] || { echo "missing from the single run: $stem.seg"; differ=1; continue; }
  cmp -s "$a/$stem.seg" "$b/$stem.seg" || { echo "labels differ: $stem.seg"; differ=1; }
done
[ "$differ" -eq 0 ] || fail "the array run's labels differ from the single-process run's"
echo "76 label files equal byte for byte"

python3 - "$a/report.ndjson" "$manifest" <<'EOF' || fail "merged report check failed"
import json, sys
records = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
expected = sorted(line.strip() for line in open(sys.argv[2]) if line.strip())
inputs = [r["input"] for r in records]
bad = [r["input"] for r in records if r.get("status") != "ok"]
if inputs != expected:
    sys.exit("merged report inputs are not the manifest's (%d records)" % len(records))
if bad:
    sys.exit("records not ok: %s" % bad[:5])
print("merged report: %d ok records, sorted by input" % len(records))
EOF

# Submitting the same run again skips every output that exists and leaves the merged report
# whole (the last record of each input wins).
before=$(stat -c %i.%Y "$a/1.seg")
timeout 300 bash "$root/scripts/slurm/submit.sh" --shards "$shards" --cpus 1 --cefm "$cefm" \
  --wait --time 5 "$manifest" "$a" > "$tmp/resubmit.out" 2>&1 ||
  { cat "$tmp/resubmit.out"; fail "resubmitting the finished run failed"; }
[ "$(stat -c %i.%Y "$a/1.seg")" = "$before" ] || fail "the resubmitted run rewrote 1.seg"
python3 - "$a/report.ndjson" <<'EOF2' || fail "merged report after resubmission"
import json, sys
records = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
assert len(records) == 76 and all(r["status"] == "ok" for r in records), len(records)
EOF2
echo "resubmission: outputs kept, merged report still 76 ok records"

# A bad input fails its shard; the merge still runs (afterany), records the failure and exits
# non-zero, so submit.sh --wait does too.
printf '%s\n' "${meshes[0]}" "$tmp/no-such-mesh.off" > "$tmp/bad-manifest.txt"
if timeout 300 bash "$root/scripts/slurm/submit.sh" --shards 2 --cpus 1 --cefm "$cefm" \
  --wait --time 5 "$tmp/bad-manifest.txt" "$tmp/out/bad" > "$tmp/bad.out" 2>&1; then
  cat "$tmp/bad.out"
  fail "submit.sh --wait succeeded on a manifest with a missing mesh"
fi
python3 - "$tmp/out/bad/report.ndjson" <<'EOF2' || fail "merged report of the failing run"
import json, sys
records = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
status = sorted(r["status"] for r in records)
assert status == ["failed", "ok"], status
EOF2
echo "a missing mesh: its shard failed, merged report has 1 ok and 1 failed, exit non-zero"

echo "PASS: Slurm array of $shards shards equals one cefm batch over 76 PSB meshes"
