#!/usr/bin/env bash
# A sharded Monte Carlo through a real Slurm (issue 15): starts a one-node cluster on this machine (munged,
# slurmctld and slurmd from Debian's munge, slurmctld and slurmd packages, configured in a temporary folder on free
# ports: nothing of the machine's own configuration is read or changed), submits
# `slvnav slurm FILE --seeds 5 --shards 3`, waits for the array job and the merge job that depends on it, checks
# that the merged folder equals `slvnav compare FILE --seeds 5` byte for byte; then tunes a forgetting factor with
# `slvnav tune --slurm` (one array job per evaluation) and checks its outputs against the same tuning run on this
# machine, byte for byte; and stops the daemons again.
#
#   local_slurm_test.sh SLVNAV SOURCE_DIR
#
# Exit 0 pass, 1 fail, 77 skip (ctest's SKIP_RETURN_CODE): the Slurm daemons are not installed, or this is not root
# (slurmd starts jobs as their user, which needs root). With SLVNAV_REQUIRE_SLURM=1 (.ci/run) a skip is a failure.
set -uo pipefail
SLVNAV=$1
SOURCE_DIR=$2

skip() {
  if [ "${SLVNAV_REQUIRE_SLURM:-0}" = 1 ]; then
    echo "FAIL: $1 (SLVNAV_REQUIRE_SLURM=1)"
    exit 1
  fi
  echo "SKIP: $1"
  exit 77
}
for b in munged munge slurmctld slurmd sbatch squeue sinfo; do
  command -v "$b" >/dev/null 2>&1 || [ -x "/usr/sbin/$b" ] || skip "$b not found (apt-get install munge slurmctld slurmd slurm-client)"
done
[ "$(id -u)" = 0 ] || skip "not root"
PATH=$PATH:/usr/sbin

T=$(mktemp -d /tmp/slvnav-slurm.XXXXXX)
cleanup() {
  for d in slurmd slurmctld munged; do
    [ -f "$T/$d.pid" ] && kill "$(cat "$T/$d.pid")" 2>/dev/null
  done
  sleep 1
  for d in slurmd slurmctld munged; do
    [ -f "$T/$d.pid" ] && kill -9 "$(cat "$T/$d.pid")" 2>/dev/null
  done
  rm -rf "$T"
}
[ "${SLVNAV_KEEP_SLURM_TMP:-0}" = 1 ] || trap cleanup EXIT
fail() {
  echo "FAIL: $1"
  for f in "$T"/log/*.log "$T"/results/merged_slurm/logs/*.out; do
    [ -f "$f" ] && { echo "--- $f"; tail -n 20 "$f"; }
  done
  exit 1
}
free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

mkdir -p "$T/state" "$T/spool" "$T/log" "$T/results"
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$T/munge.key"
munged --key-file="$T/munge.key" --socket="$T/munge.sock" --pid-file="$T/munged.pid" \
       --log-file="$T/log/munged.log" --seed-file="$T/munge.seed" --force || fail "munged did not start"
HOST=$(hostname)
cat > "$T/slurm.conf" <<EOF
ClusterName=slvnavtest
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
AuthType=auth/munge
AuthInfo=socket=$T/munge.sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=slvnav Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$T/slurm.conf
slurmctld -c || fail "slurmctld did not start"
slurmd || fail "slurmd did not start"
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 0.5
done
sinfo -h -o %T | grep -q idle || fail "the node did not come up"
echo "local Slurm up: $(sinfo -h -o '%P %D %T %N')"

printf 'include: %s/config/paper/compare.yaml\nduration_s: 20\n' "$SOURCE_DIR" > "$T/short.yaml"
cd "$T"
"$SLVNAV" compare short.yaml --seeds 5 --quiet --out "$T/results/single" || fail "the single run failed"
submitted=$("$SLVNAV" slurm short.yaml --seeds 5 --shards 3 --out "$T/results/merged") || fail "slvnav slurm failed: $submitted"
echo "$submitted"
for _ in $(seq 240); do
  [ -z "$(squeue -h 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h)" ] || fail "jobs still queued after 120 s: $(squeue)"
[ -f "$T/results/merged/montecarlo.json" ] || fail "the merge job wrote no montecarlo.json"
for i in 0 1 2; do
  [ -f "$T/results/merged_slurm/shards/shard_$i/shard.json" ] || fail "array task $i wrote no shard.json"
done
diff -r "$T/results/single" "$T/results/merged" || fail "the merged folder differs from the single run's"
echo "PASS: 3 array tasks and the merge job through Slurm; the merged folder equals compare --seeds 5 byte for byte"

# A tuning with each evaluation's seeds as one array job (tune --slurm): the same outputs as on this machine.
cat > "$T/tune_small.yaml" <<EOF
include: $SOURCE_DIR/config/paper/tune_beta.yaml
duration_s: 20
tune:
  tune_seeds: 3
  held_out_seeds: 2
  optimizer: {algorithm: bobyqa, max_evaluations: 4, tolerance: 0.01}
  landscape_points: 2
EOF
"$SLVNAV" tune tune_small.yaml --quiet --out "$T/results/tune_local" || fail "the local tuning failed"
"$SLVNAV" tune tune_small.yaml --slurm --shards 2 --quiet --out "$T/results/tune_slurm" || fail "tune --slurm failed"
evaluations=$(ls -d "$T"/results/tune_slurm_slurm/evaluation_* | wc -l)
[ "$evaluations" -ge 4 ] || fail "tune --slurm ran $evaluations array jobs, expected one per evaluation"
diff -r "$T/results/tune_local" "$T/results/tune_slurm" || fail "tune --slurm's outputs differ from the local tuning's"
echo "PASS: tune --slurm ($evaluations evaluations, one array job each) equals the local tuning byte for byte"
