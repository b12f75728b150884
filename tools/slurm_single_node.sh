#!/usr/bin/env bash
# A single-node Slurm cluster for as long as one command runs: munged, slurmctld and slurmd from Debian's munge and
# slurm-wlm, started without systemd in a folder of their own (key, sockets, state, logs, slurm.conf), one node of
# this machine's CPUs, and stopped again when the command ends. The command runs with SLURM_CONF set, so sbatch,
# squeue and sinfo (and funnel-campaign --engine slurm) talk to this cluster. Nothing outside the folder is touched.
#
# Usage: tools/slurm_single_node.sh [--dir DIR] [--keep] -- COMMAND [ARGS...]
#   --dir DIR  the cluster's folder (default: a fresh one under ${TMPDIR:-/tmp}); removed at the end unless --keep
#   --keep     keep the folder (its logs: munged.log, slurmctld.log, slurmd.log)
# Exit: the command's status; 2 on a usage error or a missing program; 3 when the cluster does not come up (the
# daemons' last log lines are printed); 77 when not root (slurmd launches jobs as any user only as root).
set -euo pipefail

usage() { echo "usage: tools/slurm_single_node.sh [--dir DIR] [--keep] -- COMMAND [ARGS...]" >&2; }

dir=""
keep=0
while (($# > 0)); do
  case "$1" in
    --dir)
      (($# >= 2)) || { echo "slurm_single_node: --dir: a folder is needed" >&2; exit 2; }
      dir="$2"
      shift 2
      ;;
    --keep) keep=1; shift ;;
    --) shift; break ;;
    *) echo "slurm_single_node: argument \"$1\" is not allowed (expected --dir DIR, --keep or -- COMMAND)" >&2
       usage; exit 2 ;;
  esac
done
(($# > 0)) || { echo "slurm_single_node: COMMAND: missing (expected -- COMMAND [ARGS...])" >&2; usage; exit 2; }

for program in munged munge slurmctld slurmd sbatch sinfo scontrol; do
  if ! command -v "$program" >/dev/null 2>&1 && [[ ! -x /usr/sbin/$program ]]; then
    echo "slurm_single_node: $program: not found (Debian packages munge and slurm-wlm; tools/setup.sh installs them)" >&2
    exit 2
  fi
done
if [[ $(id -u) -ne 0 ]]; then
  echo "slurm_single_node: needs root (slurmd starts jobs as their user); skipped" >&2
  exit 77
fi
export PATH="$PATH:/usr/sbin"

if [[ -z "$dir" ]]; then
  dir=$(mktemp -d "${TMPDIR:-/tmp}/funnelfc-slurm.XXXXXX")
else
  mkdir -p "$dir"
fi
dir=$(cd "$dir" && pwd)
mkdir -p "$dir/state" "$dir/spool"
# munged wants every folder above its socket searchable by all, which a test's private folder is not: the socket
# and munged's pid file go into a folder of their own under /tmp.
run=$(mktemp -d /tmp/funnelfc-munge.XXXXXX)
chmod 711 "$run"
socket="$run/munge.socket"
export SLURM_CONF="$dir/slurm.conf"

stop() {
  # TERM first (slurmctld saves its state, slurmd ends its job steps), KILL after 5 s; then munged.
  for pidfile in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$run/munged.pid"; do
    if [[ -s "$pidfile" ]]; then
      pid=$(cat "$pidfile")
      kill -TERM "$pid" 2>/dev/null || continue
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -KILL "$pid" 2>/dev/null || true
    fi
  done
  rm -rf "$run"
  ((keep)) || rm -rf "$dir"
}
trap stop EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

dd if=/dev/urandom of="$dir/munge.key" bs=1024 count=1 status=none
chmod 600 "$dir/munge.key"
if ! munged --socket="$socket" --key-file="$dir/munge.key" --pid-file="$run/munged.pid" \
  --log-file="$dir/munged.log" --seed-file="$dir/munged.seed" 2>/dev/null; then
  echo "slurm_single_node: munged did not start: $(grep -m1 Error "$dir/munged.log" || echo 'no log line')" >&2
  exit 3
fi

# Ports of this cluster's own (from the shell's pid), so that a second cluster or a stale one does not collide.
port=$((20000 + ($$ % 10000) * 2))
node=$(hostname -s)
cat >"$SLURM_CONF" <<EOF
# A single-node cluster made by tools/slurm_single_node.sh.
ClusterName=funnelfc
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SchedulerType=sched/builtin
ReturnToService=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=funnelfc Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld || { echo "slurm_single_node: slurmctld did not start (its log: $dir/slurmctld.log)" >&2; exit 3; }
slurmd -N "$node" || { echo "slurm_single_node: slurmd did not start (its log: $dir/slurmd.log)" >&2; exit 3; }

# Up when the node is idle (slurmd registered with slurmctld): 30 s at most.
state=""
for _ in $(seq 300); do
  state=$(sinfo --noheader --format=%t 2>/dev/null || true)
  [[ "$state" == "idle" ]] && break
  sleep 0.1
done
if [[ "$state" != "idle" ]]; then
  echo "slurm_single_node: the cluster did not come up in 30 s (node state \"$state\", expected \"idle\")" >&2
  for log in munged.log slurmctld.log slurmd.log; do
    [[ -f "$dir/$log" ]] && { echo "--- $log" >&2; tail -n 5 "$dir/$log" >&2; }
  done
  exit 3
fi

status=0
"$@" || status=$?
exit "$status"
