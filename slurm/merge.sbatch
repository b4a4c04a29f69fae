#!/usr/bin/env bash
# The join of an ilirl job array, run once every shard succeeded (afterok): the tables, the
# summary JSON (byte-identical to an unsharded run's) and, with RECORD=1, the recording.
#SBATCH --job-name=ilirl-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
parts=()
for ((k = 0; k < SHARDS; k++)); do parts+=("$OUT/part-$k.json"); done
record=()
if [ "${RECORD:-0}" = 1 ]; then record=(--out "$OUT/merged.rrd"); fi
exec "$ILIRL" merge "${parts[@]}" --summary "$OUT/summary.json" "${record[@]}" > "$OUT/tables.md"
