#!/usr/bin/env bash
# A large ensemble through SLURM shards on the local one-node cluster (bnlab issue 30 §4):
# the seeded 200-node network of benches/README.md (`random_bif.py 200 3`), ROWS rows
# sampled with seed 1, `--algo mwst --bootstrap RUNS --seed 1` as SHARDS array tasks of one
# CPU each, merged by the merge job; compared bit for bit with one process, with the
# overhead split (planning, each shard's time outside its runs, the merge) against the runs.
#
#   benches/slurm_shards.sh WORKDIR      # figures in benches/README.md ("SLURM shards at 10 000 runs")
#
# RUNS (default 10000), SHARDS (8), ROWS (5000); BNLAB the binary (default
# target/release/bnlab, built if missing); SINGLE=FILE reuses the JSON of an earlier
# single-process run of the same plan instead of running it (it takes as long as the shards).
# The cluster is the one of tests/slurm/run.sh (tests/slurm/cluster.sh: installs slurm-wlm
# and munge when missing and root, stops its daemons at exit). Each shard's and the merge's
# command is wrapped in /usr/bin/time (the only change to the scripts `bnlab slurm` writes),
# which gives each process's wall and CPU; `PART.times` gives the wall of its runs.
set -uo pipefail
W=$(realpath -m "${1:?usage: benches/slurm_shards.sh WORKDIR}")
cd "$(dirname "$0")/.."
ROOT=$(pwd)
RUNS=${RUNS:-10000}
SHARDS=${SHARDS:-8}
ROWS=${ROWS:-5000}
BNLAB=${BNLAB:-$ROOT/target/release/bnlab}
[ -x "$BNLAB" ] || cargo build --release --quiet || exit 1
BNLAB=$(realpath "$BNLAB")
mkdir -p "$W"
now() { date +%s.%N; }
say() { echo "$*" | tee -a "$W/summary.txt"; }
matrix() { sed -E 's/.*"matrix":(\[\[[^"]*\]\]),"threshold".*/\1/' "$1"; }

[ -s "$W/r200.bif" ] || python3 benches/random_bif.py 200 3 >"$W/r200.bif"
DATA="$W/r200_$ROWS.csv"
[ -s "$DATA" ] || "$BNLAB" sample "$W/r200.bif" -n "$ROWS" --seed 1 -o "$DATA" >/dev/null
ARGS=(--data "$DATA" --algo mwst --bootstrap "$RUNS" --seed 1)
say "$(date -u +%FT%TZ) $RUNS runs, $SHARDS shards, $ROWS rows, load $(cut -d' ' -f1-3 /proc/loadavg)"

CPUS=$(nproc)
if [ -n "${SINGLE:-}" ]; then
    cp "$SINGLE" "$W/single.json"
    say "single process: reused $SINGLE"
else
    /usr/bin/time -f "%e %U %S %M" -o "$W/single.time" \
        "$BNLAB" --json ensemble "${ARGS[@]}" --threads "$CPUS" >"$W/single.json" || exit 1
    read -r sw su ss sm <"$W/single.time"
    say "single process (--threads $CPUS): wall $sw s, CPU $(echo "$su + $ss" | bc) s, peak ${sm} KB"
fi

# The cluster: $T, SLURM_CONF, the daemons stopped at exit.
. "$ROOT/tests/slurm/cluster.sh"
D="$W/run"
rm -rf "$D"
t0=$(now)
"$BNLAB" slurm "${ARGS[@]}" --shards "$SHARDS" --cpus-per-task 1 --dir "$D" >/dev/null || exit 1
t1=$(now)
sed -i -E "s|^exec (.*) --shard auto|exec /usr/bin/time -f '%e %U %S %M' -o $D/logs/shard-\"\$SLURM_ARRAY_TASK_ID\".time \1 --shard auto|" "$D/ensemble.sbatch"
sed -i -E "s#^(.*) --json merge #/usr/bin/time -f '%e %U %S %M' -o $D/logs/merge.time \1 --json merge #" "$D/merge.sbatch"
grep -q /usr/bin/time "$D/ensemble.sbatch" && grep -q /usr/bin/time "$D/merge.sbatch" ||
    { echo "could not wrap the scripts' commands in /usr/bin/time"; exit 1; }
mkdir -p "$D/logs"
t2=$(now)
array=$(sbatch --parsable "$D/ensemble.sbatch" | cut -d';' -f1)
merge=$(sbatch --parsable --dependency="afterok:$array" "$D/merge.sbatch" | cut -d';' -f1)
t3=$(now)
[ -n "$array" ] && [ -n "$merge" ] || { echo "sbatch failed"; exit 1; }
while [ -n "$(squeue -h -j "$array,$merge" 2>/dev/null)" ]; do sleep 0.5; done
t4=$(now)
[ -s "$D/result.json" ] || { echo "no result.json; logs:"; tail -3 "$D"/logs/*; exit 1; }

if cmp -s <(matrix "$D/result.json") <(matrix "$W/single.json"); then same=identical; else same=DIFFERENT; fi
say "merged matrix vs single process: $same"
# Per shard: process wall, CPU; the engine's wall (its runs) from PART.times.
tot_wall=0; tot_cpu=0; tot_runs=0
for k in $(seq 0 $((SHARDS - 1))); do
    read -r w u s m <"$D/logs/shard-$k.time"
    e=$(sed -nE 's/.*"wall":([0-9.e+-]+).*/\1/p' "$D/parts/shard-$k.part.times")
    say "shard $k: wall $w s, CPU $(echo "$u + $s" | bc) s, runs' wall $e s, outside the runs $(echo "$w - $e" | bc) s, peak ${m} KB, part $(wc -c <"$D/parts/shard-$k.part") B"
    tot_wall=$(echo "$tot_wall + $w" | bc); tot_cpu=$(echo "$tot_cpu + $u + $s" | bc); tot_runs=$(echo "$tot_runs + $e" | bc)
done
read -r mw mu ms mm <"$D/logs/merge.time"
msec=$(sed -nE 's/.*"seconds":([0-9.e+-]+),"shards".*/\1/p' "$D/result.json")
plan=$(echo "$t1 - $t0" | bc)
submit=$(echo "$t3 - $t2" | bc)
outside=$(echo "$tot_wall - $tot_runs" | bc)
over=$(echo "$plan + $submit + $outside + $mw" | bc)
total=$(echo "$over + $tot_runs" | bc)
say "planning (bnlab slurm writing the scripts): $plan s; submitting both jobs: $submit s"
say "shards: $tot_wall s of process wall in all, $tot_runs s of it the runs, $outside s outside them (start, reading the CSV, planning, writing the part); CPU $tot_cpu s"
say "merge job: wall $mw s (reading and merging the parts: $msec s), CPU $(echo "$mu + $ms" | bc) s, peak ${mm} KB; parts $(cat "$D"/parts/*.part | wc -c) B"
say "overhead $over s of $total s busy time: $(echo "scale=2; 100 * $over / $total" | bc) %"
say "end to end (submit to result.json): $(echo "$t4 - $t2" | bc) s wall on $CPUS CPUs; load $(cut -d' ' -f1-3 /proc/loadavg)"
[ "$same" = identical ]
