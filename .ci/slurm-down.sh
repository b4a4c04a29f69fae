#!/usr/bin/env bash
# Stop the cluster .ci/slurm-up.sh started under $1, by its daemons' pid files (never by name).
d=$1
for f in "$d/slurmd.pid" "$d/slurmctld.pid" /run/munge/munged.pid; do
  if [ -s "$f" ]; then kill "$(cat "$f")" 2>/dev/null || true; fi
done
