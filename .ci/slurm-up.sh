#!/usr/bin/env bash
# Start a one-node Slurm cluster on this machine (Debian's slurm-wlm, as root, no systemd):
# munged, slurmctld and slurmd with their state, logs and pid files under $1.
# Stop it with .ci/slurm-down.sh $1. The same sbatch scripts run on a real cluster.
set -euo pipefail
d=$1
mkdir -p "$d/state" "$d/spool" /etc/slurm
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=local
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=localhost CPUs=$(nproc) RealMemory=4000 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
mkdir -p /run/munge && chown munge:munge /run/munge
su -s /bin/sh munge -c /usr/sbin/munged
munge -n | unmunge | grep -q Success
/usr/sbin/slurmctld -f /etc/slurm/slurm.conf
/usr/sbin/slurmd -f /etc/slurm/slurm.conf
for _ in $(seq 1 30); do
  if sinfo -h -o '%t' 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
    sinfo
    exit 0
  fi
  sleep 1
done
echo "slurm-up: the node did not become idle in 30 s" >&2
sinfo >&2 || true
cat "$d/slurmctld.log" "$d/slurmd.log" >&2 || true
exit 1
