#!/usr/bin/env bash
# A real one-node SLURM cluster on this machine, for `bnlab slurm` and `bnlab merge`.
#
# Installs Debian's slurm-wlm and munge when sbatch is missing and this runs as root, starts
# munged, slurmctld and slurmd from a slurm.conf generated into a temporary directory (this
# host only, proctrack/linuxproc, task/none, no cgroups, no accounting), then:
#   1. submits an ALARM ensemble as an array of 4 shards plus the merge job (bnlab slurm
#      --submit) and compares the merged matrix with the single-process one, byte for byte;
#   2. re-runs one shard by hand and compares its part file with the cluster's, byte for byte;
#   3. submits the array again with one shard cancelled on purpose, checks that merge names
#      the missing runs and exits 1, that --allow-partial records the partial merge, that
#      merge --status calls the shard missing, and that slurm --resubmit-missing completes
#      the result (byte-identical matrix again);
# and stops the daemons it started, by PID.
#
# When SLURM cannot be had (not installed and not root, or apt-get fails, e.g. no network)
# it says so in one line and exits 0: CI must pass on a clean clone without network, and the
# merge itself (byte-identity, missing and foreign parts) is also tested by `cargo test`,
# which always runs. Set BNLAB_REQUIRE_SLURM=1 to make that case fail instead. A cluster
# that comes up but gives a wrong result always fails (exit 1).
set -uo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
T0=$(date +%s)
unavailable() {
    echo "slurm: SKIPPED, SLURM not available: $1"
    if [ "${BNLAB_REQUIRE_SLURM:-0}" = 1 ]; then exit 1; fi
    exit 0
}

if ! command -v sbatch >/dev/null 2>&1; then
    if [ "$(id -u)" != 0 ]; then
        unavailable "sbatch is not installed and this is not root, so it cannot be installed"
    fi
    if ! command -v apt-get >/dev/null 2>&1; then
        unavailable "sbatch is not installed and there is no apt-get to install slurm-wlm"
    fi
    export DEBIAN_FRONTEND=noninteractive
    if ! timeout 150 apt-get update -qq >/tmp/bnlab-slurm-apt.log 2>&1 ||
        ! timeout 150 apt-get install -y -qq slurm-wlm munge >>/tmp/bnlab-slurm-apt.log 2>&1; then
        unavailable "apt-get install slurm-wlm munge failed (see /tmp/bnlab-slurm-apt.log; no network?)"
    fi
fi
for c in munged slurmctld slurmd sbatch squeue scancel scontrol; do
    command -v "$c" >/dev/null 2>&1 || PATH="$PATH:/usr/sbin"
    command -v "$c" >/dev/null 2>&1 || unavailable "$c is missing after installing slurm-wlm and munge"
done
if [ "$(id -u)" != 0 ]; then
    unavailable "slurmd must run as root to start jobs, and this is not root"
fi

cargo build --release --quiet || { echo "slurm: 0 passed, 1 failed (cargo build)"; exit 1; }
BNLAB="$ROOT/target/release/bnlab"
DATA="$ROOT/data/samples/alarm5000.csv"
# 16 runs: 8 bootstrap resamples x 2 restarts of hill climbing on ALARM (37 nodes).
ARGS=(--data "$DATA" --algo hc --bootstrap 8 --restarts 2 --seed 7)

T=$(mktemp -d /tmp/bnlab-slurm.XXXXXX)
chmod 700 "$T"
PIDS=()
cleanup() {
    for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done
    for p in "${PIDS[@]}"; do
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$p" 2>/dev/null
    done
    rm -rf "$T"
}
trap cleanup EXIT

# munge: a fresh key and socket in the temp dir.
mkdir -p "$T/munge" && chmod 700 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
SOCK="$T/munge/munge.socket"
munged -F -f --key-file="$T/munge/munge.key" --socket="$SOCK" --pid-file="$T/munge/munged.pid" \
    --log-file="$T/munge/munged.log" --seed-file="$T/munge/munged.seed" >"$T/munge/out" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$SOCK" ] && break; sleep 0.1; done
[ -S "$SOCK" ] || unavailable "munged did not start: $(tail -1 "$T/munge/out" "$T/munge/munged.log" 2>/dev/null | tr '\n' ' ')"

# Ports that are free (SLURM's defaults may be taken by a real cluster on this host).
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])' 2>/dev/null || echo $((20000 + RANDOM % 20000)); }
HOST=$(hostname -s)
CPUS=$(nproc)
mkdir -p "$T/state" "$T/spool"
cat >"$T/slurm.conf" <<EOF
ClusterName=bnlabtest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$(port)
SlurmdPort=$(port)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$SOCK
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=600
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=test Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"
slurmctld -D -i -c -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" -N "$HOST" >"$T/slurmd.out" 2>&1 &
PIDS+=($!)
up=0
for _ in $(seq 100); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then up=1; break; fi
    sleep 0.3
done
if [ "$up" != 1 ]; then
    unavailable "the local cluster did not come up: $(tail -2 "$T/slurmctld.log" "$T/slurmd.log" 2>/dev/null | tr '\n' ' ' | cut -c1-300)"
fi

PASS=0
FAIL=0
ok() { echo "ok: $1"; PASS=$((PASS + 1)); }
bad() { echo "FAILED: $1"; FAIL=$((FAIL + 1)); }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }
matrix() { sed -E 's/.*"matrix":(\[\[[^"]*\]\]),"threshold".*/\1/' "$1"; }
# Waits until the scheduler no longer holds any of the given jobs.
wait_jobs() {
    for _ in $(seq 600); do
        [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
        sleep 0.3
    done
    return 1
}
json_field() { sed -E "s/.*\"$2\":\"?([^\",}]*).*/\1/" <<<"$1"; }

"$BNLAB" --json ensemble "${ARGS[@]}" --threads "$CPUS" >"$T/single.json" || bad "single-process ensemble"
matrix "$T/single.json" >"$T/single.matrix"

# 1. The array and the merge job.
out=$("$BNLAB" --json slurm "${ARGS[@]}" --shards 4 --dir "$T/run1" --time 10:00 --submit)
array=$(json_field "$out" array)
merge=$(json_field "$out" merge)
check "bnlab slurm --submit printed job ids" '[ -n "$array" ] && [ -n "$merge" ]'
wait_jobs "$array,$merge" || bad "jobs finished within 3 minutes"
check "the merge job wrote result.json" '[ -s "$T/run1/result.json" ]'
check "merged matrix is byte-identical to the single process" 'cmp -s <(matrix "$T/run1/result.json") "$T/single.matrix"'
check "merge reports 16 runs of 16, 4 of 4 shards" 'grep -q "\"runs\":16,\"finished\":16" "$T/run1/result.json" && grep -q "\"merged\":\[0,1,2,3\]" "$T/run1/result.json"'

# 2. A shard run again by hand gives the same part.
"$BNLAB" ensemble "${ARGS[@]}" --threads 1 --shard 1/4 --part-out "$T/again.part" >/dev/null
check "re-running shard 1 gives a byte-identical part" 'cmp -s "$T/again.part" "$T/run1/parts/shard-1.part"'

# 3. One shard cancelled on purpose, then resubmitted.
"$BNLAB" slurm "${ARGS[@]}" --shards 4 --dir "$T/run2" >/dev/null
jid=$(sbatch --parsable --hold "$T/run2/ensemble.sbatch" | cut -d';' -f1)
scancel "${jid}_2"
scontrol release "$jid" >/dev/null
wait_jobs "$jid" || bad "the array of run 2 finished"
msg=$("$BNLAB" merge --dir "$T/run2" 2>&1 >/dev/null)
rc=$?
check "merge of an incomplete array exits 1" '[ "$rc" = 1 ]'
check "merge names the missing runs 2, 6, 10, 14" 'grep -q "runs 2, 6, 10, 14 are missing" <<<"$msg"'
part=$("$BNLAB" --json merge --dir "$T/run2" --allow-partial 2>/dev/null)
check "merge --allow-partial records the partial merge" 'grep -q "\"partial\":true" <<<"$part" && grep -q "\"missing_runs\":\[2,6,10,14\]" <<<"$part"'
st=$("$BNLAB" merge --status "$T/run2")
check "merge --status calls shard 2 missing and 3 done" 'grep -q "shard 2: missing" <<<"$st" && grep -q "shard 3: done" <<<"$st"'
out=$("$BNLAB" --json slurm --resubmit-missing "$T/run2")
check "resubmit-missing resubmits shard 2 only" 'grep -q "\"resubmitted\":\[2\]" <<<"$out"'
wait_jobs "$(json_field "$out" array),$(json_field "$out" merge)" || bad "resubmitted jobs finished"
check "the completed result is byte-identical to the single process" '[ -s "$T/run2/result.json" ] && cmp -s <(matrix "$T/run2/result.json") "$T/single.matrix"'
out=$("$BNLAB" slurm --resubmit-missing "$T/run2")
check "nothing left to resubmit" 'grep -q "nothing to resubmit" <<<"$out"'

if [ "$FAIL" != 0 ]; then
    echo "--- slurmctld.log (tail)"; tail -5 "$T/slurmctld.log"
    echo "--- logs"; tail -3 "$T"/run*/logs/* 2>/dev/null
fi
echo "slurm: $PASS passed, $FAIL failed ($(($(date +%s) - T0)) s)"
[ "$FAIL" = 0 ]
