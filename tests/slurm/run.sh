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
BNLAB="$ROOT/target/release/bnlab"
DATA="$ROOT/data/samples/alarm5000.csv"
# 16 runs: 8 bootstrap resamples x 2 restarts of hill climbing on ALARM (37 nodes).
ARGS=(--data "$DATA" --algo hc --bootstrap 8 --restarts 2 --seed 7)

# The cluster: $T, $CPUS, SLURM_CONF, and the daemons stopped at exit.
. "$ROOT/tests/slurm/cluster.sh"

cargo build --release --quiet || { echo "slurm: 0 passed, 1 failed (cargo build)"; exit 1; }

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
