#!/usr/bin/env bash
# Run an ilirl seed sweep as a Slurm job array plus a merge job:
#
#   slurm/submit.sh [--wait] SHARDS OUTDIR COMMAND [ARGS...]
#   e.g. slurm/submit.sh 8 /shared/ilirl/paper paper --seeds 200
#
# SHARDS array tasks each run `ilirl COMMAND ARGS --shard K/SHARDS --summary OUTDIR/part-K.json`
# (COMMAND: paper or experiment); one merge job, started only when every task succeeded
# (--dependency=afterok), writes OUTDIR/summary.json and OUTDIR/tables.md. OUTDIR must be on a
# file system every node sees. Logs: OUTDIR/logs/shard-K.log and merge.log. With --wait the
# script returns when the merge job ends, with its exit code (non-zero if a shard failed:
# the merge is then cancelled). Environment: ILIRL (the binary; default `ilirl` on PATH, else
# target/release/ilirl), RECORD=1 (shards and merge also write .rrd recordings), and any
# sbatch option through SBATCH_* variables (e.g. SBATCH_PARTITION).
#
# Rerun one failed task K with the same arguments, then merge again:
#   sbatch --array=K -o OUTDIR/logs/shard-%a.log --export=ALL,ILIRL=...,OUT=OUTDIR \
#     slurm/shard.sbatch COMMAND ARGS...
#   SHARDS=N OUT=OUTDIR ILIRL=... sbatch slurm/merge.sbatch
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
wait=()
if [ "${1:-}" = --wait ]; then
  wait=(--wait)
  shift
fi
if [ $# -lt 3 ]; then
  sed -n '2,20p' "$0" >&2
  exit 2
fi
shards=$1
out=$2
shift 2
case "$shards" in
  '' | *[!0-9]* | 0) echo "submit.sh: SHARDS must be a positive integer, got '$shards'" >&2; exit 2 ;;
esac
ilirl=${ILIRL:-$(command -v ilirl || echo "$PWD/target/release/ilirl")}
ilirl=$(cd "$(dirname "$ilirl")" && pwd)/$(basename "$ilirl")
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
# A previous run's outputs and logs (its diagnostics below would be taken for this run's).
rm -f "$out"/part-*.json "$out"/part-*.rrd "$out/summary.json" "$out/tables.md" \
  "$out/merged.rrd" "$out"/logs/shard-*.log "$out/logs/merge.log"
export ILIRL="$ilirl" OUT="$out" SHARDS="$shards" RECORD="${RECORD:-0}"
array=$(sbatch --parsable --array="0-$((shards - 1))" -o "$out/logs/shard-%a.log" \
  --export=ALL "$here/shard.sbatch" "$@")
echo "submitted array job $array ($shards shards of: ilirl $*)"
merge_args=(--parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes
  -o "$out/logs/merge.log" --export=ALL)
if [ ${#wait[@]} -eq 0 ]; then
  merge=$(sbatch "${merge_args[@]}" "$here/merge.sbatch")
  echo "submitted merge job $merge; results in $out/summary.json when it ends"
else
  echo "waiting for the merge job (after every shard)"
  rc=0
  merge=$(sbatch "${merge_args[@]}" "${wait[@]}" "$here/merge.sbatch") || rc=$?
  # A cancelled merge (a shard failed, so afterok can never hold) is not always a non-zero
  # exit of `sbatch --wait`: the merged summary, written atomically, is the proof of success;
  # a non-zero exit of the merge job is a failure even with a summary.
  if [ ! -s "$out/summary.json" ]; then
    echo "submit.sh: no merged summary: a shard or the merge failed" >&2
    for log in "$out"/logs/shard-*.log "$out/logs/merge.log"; do
      if [ -f "$log" ] && grep -q '^error' "$log"; then
        echo "--- $log" >&2
        tail -n 5 "$log" >&2
      fi
    done
    if [ "$rc" -eq 0 ]; then rc=1; fi
    exit "$rc"
  fi
  if [ "$rc" -ne 0 ]; then
    echo "submit.sh: merge job ${merge:-?} ended with exit code $rc (see $out/logs/merge.log)" >&2
    exit "$rc"
  fi
  echo "merge job ${merge:-?} done: $out/summary.json"
fi
