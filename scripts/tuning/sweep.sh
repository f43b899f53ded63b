#!/usr/bin/env bash
# One row of a tuning table: train ALGO at PRESET with the given overrides on
# each seed, at the selection protocol (8 obstacles unless --obstacles is
# among the arguments, 200,000 steps, learning curve every 10,000 steps on 10
# episodes, final evaluation 40 episodes on seed + 9999), two runs at a time
# at low priority, then print one line per seed and the mean.
#
#   bash scripts/tuning/sweep.sh OUT ALGO PRESET "SEEDS" [train arguments...]
#   bash scripts/tuning/sweep.sh runs/tuning/dqn/ar5 dqn tuned "1 2 3" --set action_repeat=5
#
# Environment: AEROGRAD (the binary, default build/apps/aerograd), JOBS (2).
# Runs that are complete are skipped, so a row can be extended by new seeds.
set -euo pipefail
out=$1 algo=$2 preset=$3 seeds=$4
shift 4
bin=${AEROGRAD:-build/apps/aerograd}
mkdir -p "$out"
# One shell command per seed; the arguments are quoted so that values such as
# obs_scale=[5,5,...] reach the tool as they were given.
command=$(printf '%q ' "$bin" train --algo "$algo" --preset "$preset" --quiet --checkpoint-every 0 "$@")
printf '%s\n' $seeds | nice -n 10 parallel -j "${JOBS:-2}" --halt now,fail=1 \
  "$command --seed {} --out $(printf '%q' "$out")/s{} > $(printf '%q' "$out")/s{}.log 2>&1 || { cat $(printf '%q' "$out")/s{}.log; exit 1; }"
bash "$(dirname "$0")/summary.sh" "$out"
