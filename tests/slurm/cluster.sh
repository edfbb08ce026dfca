# Sourced by tests/slurm/run.sh and benches/slurm_shards.sh: a real one-node SLURM cluster
# on this machine. Installs Debian's slurm-wlm and munge when sbatch is missing and this runs
# as root, then starts munged, slurmctld and slurmd from a slurm.conf generated into a fresh
# temporary directory $T (this host only, proctrack/linuxproc, task/none, no cgroups, no
# accounting) and exports SLURM_CONF. The caller gets $T, $CPUS and the daemons' PIDs in
# PIDS; an EXIT trap stops them by PID and removes $T. When SLURM cannot be had it calls
# `unavailable`, which says so in one line and exits 0 (1 with BNLAB_REQUIRE_SLURM=1).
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
