#!/usr/bin/env bash
# A real single-node SLURM on this machine, a small granresp study submitted through it as a
# job array with a dependent merge, and its results.csv compared with the one of a plain
# `granresp study run` + `merge` of the same study (wall and CPU columns ignored).
# Runs as root; installs Debian's slurmctld, slurmd, slurm-client and munge when missing;
# keeps every state, spool, socket and log file under one temporary folder; stops its
# daemons by their pids on exit. Usage: tools/slurm/check.sh [granresp binary]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
if [ "$(id -u)" != 0 ]; then
  echo "tools/slurm/check.sh: must run as root (it starts slurmctld, slurmd and munged)" >&2
  exit 1
fi
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
  || ! command -v munged >/dev/null; then
  apt-get update
  DEBIAN_FRONTEND=noninteractive apt-get install -y slurmctld slurmd slurm-client munge
fi
BIN=${1:-$ROOT/target/release/granresp}
if [ ! -x "$BIN" ]; then
  (cd "$ROOT" && cargo build --release)
fi
BIN=$(realpath "$BIN")

T=$(mktemp -d /tmp/granresp-slurm.XXXXXX)
chmod 0755 "$T" # munged wants its socket folder searchable by all
PIDS=()
cleanup() {
  local rc=$?
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  if [ "$rc" != 0 ]; then
    echo "tools/slurm/check.sh: FAILED (rc $rc); logs kept in $T" >&2
    tail -n 20 "$T"/*.log 2>/dev/null >&2 || true
  else
    rm -rf "$T"
  fi
}
trap cleanup EXIT

# munge on a key of our own, its socket in $T; auth/none if it cannot start here.
AUTH=none
AUTHINFO=
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 0400 "$T/munge.key"
munged -F -f --key-file="$T/munge.key" --socket="$T/munge.sock" --pid-file="$T/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munged.seed" >"$T/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$T/munge.sock" ] && break; sleep 0.1; done
if munge --socket="$T/munge.sock" -n 2>/dev/null | unmunge --socket="$T/munge.sock" >/dev/null 2>&1; then
  AUTH=munge
  AUTHINFO="AuthInfo=socket=$T/munge.sock"
else
  echo "munged did not start here (see $T/munged.log): using auth/none" >&2
fi

HOST=$(hostname -s)
NODE=$(slurmd -C | head -n 1)
cat >"$T/slurm.conf" <<CONF
ClusterName=granresp-check
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/$AUTH
CredType=cred/$AUTH
$AUTHINFO
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
$NODE State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p "$T/state" "$T/spool"
export SLURM_CONF="$T/slurm.conf"
slurmctld -D -f "$SLURM_CONF" >"$T/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" >"$T/slurmd.out" 2>&1 &
PIDS+=($!)
state=
for _ in $(seq 120); do
  state=$(sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
if [ "$state" != idle ]; then
  echo "node $HOST not idle after 60 s (state '$state')" >&2
  exit 1
fi
echo "SLURM $(sinfo -V) up on $HOST with auth/$AUTH"

# Waits (up to 5 min) for job $1 to end; prints and returns its final state.
wait_job() {
  local st=
  for _ in $(seq 600); do
    st=$(scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1)
    case "$st" in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) break ;; esac
    sleep 0.5
  done
  echo "$st"
}

# A 2 x 2 study on paper-100 layers, one realization, a few points per layer.
cat >"$T/study.toml" <<STUDY
version = 1
preset = "paper-100"
sizes = [100]
realizations = [1]
[response]
depths = [0.5, 1.0]
spacing = 12.0
[grid]
"contact.mu" = [0.3, 0.5]
"response.f0" = [2.0, 5.0]
STUDY
"$BIN" study slurm "$T/study.toml" --out "$T/slurm-out" --time-per-task 5
sed -n 1,12p "$T/slurm-out/study.sbatch"
(cd "$T" && sh "$T/slurm-out/submit.sh") | tee "$T/submit.txt"
MERGE=$(sed -n 's/.*merge job \([0-9]*\).*/\1/p' "$T/submit.txt")
jobstate=$(wait_job "$MERGE")
echo "merge job $MERGE: $jobstate"
ls "$T/slurm-out/slurm"
cat "$T"/slurm-out/slurm/merge_*.out
[ "$jobstate" = COMPLETED ] || { echo "the merge job did not complete" >&2; exit 1; }

# The same study without SLURM.
"$BIN" study run "$T/study.toml" --out "$T/local" --quiet
"$BIN" study merge "$T/study.toml" --out "$T/local"
strip() { # every column but wall_s and cpu_s
  awk -F, 'NR==1 { for (i = 1; i <= NF; i++) if ($i != "wall_s" && $i != "cpu_s") keep[i] = 1 }
    { line = ""; for (i = 1; i <= NF; i++) if (keep[i]) line = line (line == "" ? "" : ",") $i; print line }' "$1"
}
if diff <(strip "$T/slurm-out/results.csv") <(strip "$T/local/results.csv"); then
  echo "tools/slurm/check.sh: OK: results.csv through SLURM ($(($(wc -l <"$T/local/results.csv") - 1)) rows) equals the local run's"
else
  echo "tools/slurm/check.sh: results.csv through SLURM differs from the local run's" >&2
  exit 1
fi

# Requeue safety: an array element requeued (killed) while it deposits its layer runs again
# and continues from the checkpoint its first run left; the results equal a local run's.
# A paper-1600 layer (about 10 s of deposition on 2 threads): paper-400, which ends its
# deposition with the static solve, deposits in well under a second and was often past it.
cat >"$T/requeue.toml" <<STUDY
version = 1
preset = "paper-1600"
sizes = [1600]
realizations = [1]
[response]
depths = [1.0]
spacing = 20.0
STUDY
"$BIN" study slurm "$T/requeue.toml" --out "$T/rq" --time-per-task 5 --checkpoint-every 0.3 >/dev/null
(cd "$T" && sh "$T/rq/submit.sh") | tee "$T/rq-submit.txt"
ARRAY=$(sed -n 's/.*array job \([0-9]*\).*/\1/p' "$T/rq-submit.txt")
MERGE=$(sed -n 's/.*merge job \([0-9]*\).*/\1/p' "$T/rq-submit.txt")
for _ in $(seq 1200); do
  compgen -G "$T/rq/tasks/*/partial.ckpt" >/dev/null && break
  sleep 0.05
done
compgen -G "$T/rq/tasks/*/partial.ckpt" >/dev/null || { echo "no partial checkpoint of the deposition" >&2; exit 1; }
scontrol requeue "${ARRAY}_0"
# SLURM holds a requeued job back for two minutes (its begin time): once it is pending again,
# let it start at once.
for _ in $(seq 300); do
  scontrol show job "${ARRAY}_0" 2>/dev/null | grep -q "JobState=PENDING" && break
  sleep 0.1
done
scontrol update JobId="${ARRAY}_0" StartTime=now
echo "requeued ${ARRAY}_0 after its first checkpoint"
jobstate=$(wait_job "$MERGE")
echo "merge job $MERGE: $jobstate"
[ "$jobstate" = COMPLETED ] || { echo "the merge job after the requeue did not complete" >&2; exit 1; }
cat "$T"/rq/slurm/"${ARRAY}"_0.out
grep -q "interrupted; state saved in" "$T"/rq/slurm/"${ARRAY}"_0.out \
  || { echo "the requeued element's first run did not save its state on SIGTERM" >&2; exit 1; }
grep -q "continuing the deposition at step" "$T"/rq/slurm/"${ARRAY}"_0.out \
  || { echo "the requeued element did not continue from its checkpoint" >&2; exit 1; }
"$BIN" study run "$T/requeue.toml" --out "$T/rq-local" --quiet
"$BIN" study merge "$T/requeue.toml" --out "$T/rq-local"
if diff <(strip "$T/rq/results.csv") <(strip "$T/rq-local/results.csv"); then
  echo "tools/slurm/check.sh: OK: a requeued element continued from its checkpoint and its results equal the local run's"
else
  echo "tools/slurm/check.sh: results of the requeued study differ from the local run's" >&2
  exit 1
fi
