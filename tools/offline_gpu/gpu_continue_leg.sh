#!/usr/bin/env bash
# The next leg of a run begun on this (still warm) GPU host: find the newest run folder whose name ends
# in _FROM_RUN, read how many iterations its last model_N.pt holds (N + 1), and train exactly the ones
# left to TOTAL_ITERATIONS through gpu_train_leg.sh, so a model's budget is the same however many legs
# it took.
#   bash tools/offline_gpu/gpu_continue_leg.sh TASK FROM_RUN NEW_RUN TOTAL_ITERATIONS SECONDS [train.py flags...]
set -uo pipefail
task=$1 from=$2 run=$3 total=$4 seconds=$5
shift 5
root=${LEGGED_GYM_LOG_ROOT:-$HOME/logs}
dir=$(ls -d "$root"/*/*_"$from" 2>/dev/null | sort | tail -1)
[ -d "$dir" ] || { echo "no run folder *_$from under $root"; exit 1; }
last=$(ls "$dir"/model_*.pt | sed 's/.*model_\([0-9]*\)\.pt/\1/' | sort -n | tail -1)
left=$((total - last - 1))
[ "$left" -gt 0 ] || { echo "$dir already holds $((last + 1)) of $total iterations"; exit 0; }
echo "resuming $dir at model_$last: $left of $total iterations left"
exec bash "$(dirname "$0")/gpu_train_leg.sh" "$task" "$run" "$seconds" "$@" --max_iterations "$left" \
  --resume --load_run "$dir"
