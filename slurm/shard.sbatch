#!/usr/bin/env bash
# One task of an ilirl job array: shard SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT.
# Submitted by slurm/submit.sh, which sets ILIRL (the binary), OUT (a directory every node
# sees) and RECORD (1: also write each shard's .rrd, needed for a merged recording).
#SBATCH --job-name=ilirl-shard
#SBATCH --cpus-per-task=1
set -euo pipefail
k=$SLURM_ARRAY_TASK_ID
n=$SLURM_ARRAY_TASK_COUNT
record=()
if [ "${RECORD:-0}" = 1 ]; then record=(--out "$OUT/part-$k.rrd"); fi
exec "$ILIRL" "$@" --shard "$k/$n" --summary "$OUT/part-$k.json" "${record[@]}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}"
