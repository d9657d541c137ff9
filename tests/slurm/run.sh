#!/usr/bin/env bash
# The cluster path on a real Slurm: starts a single-node cluster from Debian's packages (munge,
# slurmctld and slurmd on this host, slurm.conf generated), submits the README's job array
# (examples/slurm/dlc_sweep.sbatch) over 4 shards of a small lane-change sweep, waits, merges the
# shards with `sweep-merge` and checks that the merged sweep.csv equals the same sweep run on
# one machine. Installs slurm-wlm and munge when they are missing; fails (never skips) when it
# cannot. Needs root (it starts the daemons). Usage: tests/slurm/run.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
cargo build --release --quiet
# the time it prints is the cluster's, from the daemons' start to the comparison (in CI the
# build above takes about a minute: `cargo test` built blocksim against its dependencies with
# the features the dev-dependencies add, so the plain build compiles blocksim again)
started=$(date +%s)
blocksim="$root/target/release/blocksim"

work="$(mktemp -d /tmp/blocksim-slurm.XXXXXX)"
chmod 755 "$work"
host="$(hostname -s)"
cpus="$(nproc)"
conf="$work/slurm.conf"

# Stops the daemon whose pid is in file $1 and waits (up to 10 s) until it has exited, so that
# it no longer writes its state while the folder is removed.
stop_daemon() {
    [[ -f "$1" ]] || return 0
    local pid
    pid="$(cat "$1")"
    kill "$pid" 2>/dev/null || return 0
    for _ in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 0.2
    done
}

stop() {
    stop_daemon "$work/slurmd.pid"
    stop_daemon "$work/slurmctld.pid"
    stop_daemon "$work/munge/munged.pid"
    if [[ "${1:-}" == failed ]]; then
        echo "--- slurmctld log" >&2; tail -20 "$work/slurmctld.log" >&2 || true
        echo "--- slurmd log" >&2; tail -20 "$work/slurmd.log" >&2 || true
        echo "(the cluster's files are kept in $work)" >&2
    else
        rm -rf "$work"
    fi
}
trap 'stop failed; trap - EXIT' ERR
trap 'stop' EXIT

# munge: a key of this run, the daemon as its own user
mkdir -p /run/munge "$work/munge"
chown munge:munge /run/munge "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chown munge:munge "$work/munge/munge.key"
chmod 400 "$work/munge/munge.key"
runuser -u munge -- munged --key-file="$work/munge/munge.key" \
    --socket=/run/munge/munge.socket.2 --pid-file="$work/munge/munged.pid" \
    --log-file="$work/munge/munged.log" --seed-file="$work/munge/seed" --force

cat > "$conf" <<CONF
ClusterName=blocksim-test
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
CryptoType=crypto/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF="$conf"
slurmctld -f "$conf"
slurmd -f "$conf" -N "$host"
for _ in $(seq 60); do
    sinfo -h -o %T 2>/dev/null | grep -qE '^idle' && break
    sleep 1
done
sinfo -h -o %T | grep -qE '^idle' || { echo "the Slurm node did not come up" >&2; false; }

# the README's job array, 4 shards of a 2 × 2 × 3 sweep
speeds=30,45,60
lengths=34.29,27
out="$work/big"
mkdir -p "$out"
# the job inherits this environment (`--export` would split the lists at their commas)
job=$(BLOCKSIM="$blocksim" SPEEDS="$speeds" LENGTHS="$lengths" OUT="$out" \
    sbatch --parsable --wait --array=1-4 --cpus-per-task=1 --chdir="$root" --export=ALL \
    --output="$work/shard-%a.out" examples/slurm/dlc_sweep.sbatch)
echo "job $job finished"
for k in 1 2 3 4; do
    [[ -f "$out/shard-$k/sweep.csv" ]] || { echo "shard $k wrote no sweep.csv:" >&2; cat "$work/shard-$k.out" >&2; false; }
done
"$blocksim" sweep-merge "$out"/shard-* --out "$work/merged" >/dev/null
"$blocksim" sweep diagrams/dlc.yaml --set "speed_kmh=$speeds" --set "lane_change_length=$lengths" \
    --variant suspension=passive,mr --log none --no-progress --out "$work/local" >/dev/null

# equal but for the timing column
strip() { python3 -c "
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
drop = rows[0].index('wall_s')
for r in rows: print(','.join(v for i, v in enumerate(r) if i != drop))" "$1"; }
if ! diff <(strip "$work/merged/sweep.csv") <(strip "$work/local/sweep.csv") >/dev/null; then
    echo "the merged shards differ from the local sweep" >&2
    false
fi
cases=$(($(wc -l < "$work/merged/sweep.csv") - 1))
echo "slurm: 4 shards of $cases cases through sbatch, merged, equal to the local sweep, in $(($(date +%s) - started)) s"
