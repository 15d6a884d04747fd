#!/usr/bin/env bash
# A real single-node Slurm on localhost runs a 4-shard Monte Carlo as a job array; the merged
# result must equal the unsharded run byte for byte (every file but manifest.json). Starts
# munged, slurmctld and slurmd (as root, proctrack/linuxproc, task/none, private ports and
# directories) and stops exactly those on exit. Installs Debian's slurm-wlm and munge when
# missing. Usage: tools/slurm/test-local-cluster.sh [RSMC_BINARY]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
rsmc=${1:-$repo/target/debug/rsmc}
[ -x "$rsmc" ] || { echo "test-local-cluster: no rsmc binary at $rsmc (build it first)" >&2; exit 2; }
rsmc="$(cd "$(dirname "$rsmc")" && pwd)/$(basename "$rsmc")" # the jobs run elsewhere

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "== installing slurm-wlm and munge (Debian)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

work=$(mktemp -d /tmp/rsmc-slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT INT TERM

host=$(hostname -s)
mkdir -p "$work"/{state,spool,munge,out}
# munge with its own key, socket and pid file (never the system's daemon)
key="$work/munge/munge.key"
dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
chmod 400 "$key"
sock="$work/munge/munge.socket"
munged --force --key-file="$key" --socket="$sock" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed"
sleep 0.3
pids+=("$(cat "$work/munge/munged.pid")")

cat > "$work/slurm.conf" <<CONF
ClusterName=rsmctest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
MaxArraySize=1000
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=rsmc Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"

slurmctld -D -f "$SLURM_CONF" >"$work/slurmctld.out" 2>&1 &
pids+=("$!")
slurmd -D -f "$SLURM_CONF" >"$work/slurmd.out" 2>&1 &
pids+=("$!")

# wait for the node to come up
for _ in $(seq 1 100); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null | head -1 || true)
  [ "$state" = "idle" ] && break
  sleep 0.2
done
if [ "${state:-}" != "idle" ]; then
  echo "test-local-cluster: the node did not come up (state '${state:-none}')" >&2
  tail -20 "$work/slurmctld.log" "$work/slurmd.log" >&2 || true
  exit 1
fi

# a small study: 2 000 one-second runs
study="$work/study.toml"
cat > "$study" <<TOML
name = "slurm-test"
scenario = "$repo/scenarios/paper-step.toml"
samples = 2000
seed = 11
[set]
duration = 1.0
"simulation.dt" = 1e-3
"simulation.metrics_tail" = 0.2
[vary."plant.m"]
dist = "uniform"
low = 0.8
high = 2.0
[vary."sensor.noise_std"]
dist = "log_normal"
median = 1e-4
sigma = 0.5
high = 1e-3
[pass]
settling_time_s = { max = 0.9 }
TOML

echo "== sbatch --array=1-4 (job array on the local Slurm)"
start=$(date +%s.%N)
cd "$work"
if ! RSMC="$rsmc" sbatch --wait --array=1-4 --cpus-per-task=1 --export=ALL \
  "$here/montecarlo-array.sh" "$study" "$work/out" >"$work/sbatch.out" 2>&1; then
  echo "test-local-cluster: the job array failed:" >&2
  cat "$work/sbatch.out" >&2
  for f in "$work"/rsmc-mc-*.out; do echo "--- $f" >&2; cat "$f" >&2; done
  tail -20 "$work/slurmd.log" >&2 || true
  exit 1
fi
cat "$work/sbatch.out"
end=$(date +%s.%N)
for k in 1 2 3 4; do
  [ -f "$work/out/shard-$k/shard.json" ] || {
    echo "test-local-cluster: shard $k did not finish" >&2
    cat "$work"/rsmc-mc-*_"$k".out >&2 || true
    exit 1
  }
done
"$rsmc" merge "$work"/out/shard-* --out "$work/merged" >/dev/null
"$rsmc" montecarlo "$study" --out "$work/single" >/dev/null

differ=0
files=0
for f in "$work/single"/*; do
  name=$(basename "$f")
  [ "$name" = manifest.json ] && continue
  files=$((files + 1))
  if ! cmp -s "$f" "$work/merged/$name"; then
    echo "test-local-cluster: $name differs between the merged shards and the unsharded run" >&2
    differ=$((differ + 1))
  fi
done
extra=$(comm -13 <(ls "$work/single" | grep -v manifest.json) <(ls "$work/merged" | grep -v manifest.json) | wc -l)
printf 'slurm job array: 4 shards in %.1f s, merged = unsharded in %d files (%d differ, %d extra)\n' \
  "$(awk "BEGIN { print $end - $start }")" "$files" "$differ" "$extra"
[ "$differ" = 0 ] && [ "$extra" = 0 ]
