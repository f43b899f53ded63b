#!/usr/bin/env bash
# The DQN rows of docs/tuning.md ("DQN, second round"), each on seeds 1-3 at
# the selection protocol, from the open-arena base line. Run by the frozen
# build (0ab477d, -DAEROGRAD_ARCH=x86-64-v3) they give the table's rows byte
# for byte; another build may differ in the last bits and so in the runs.
#
#   AEROGRAD=path/to/aerograd bash scripts/tuning/dqn_rows.sh OUT [ROW...]
#
# OUT/ROW/sN are the runs (complete runs are skipped); with no ROW, every row.
set -euo pipefail
set -f  # obs_scale=[...] is a value, not a pattern
out=${1:?usage: AEROGRAD=... bash scripts/tuning/dqn_rows.sh OUT [ROW...]}
shift
here=$(dirname "$0")
base=(--set loss=huber --set grad_clip_norm=10 --set epsilon_schedule=linear --set exploration_fraction=0.3)
g5=(--set 'obs_scale=[5,5,5,1,1,1,1,5,1,1,1,1,1,1,1,1]')
declare -A rows=(
  [base]=""
  [g5]="${g5[*]}"
  [g5_rs01]="${g5[*]} --set reward_scale=0.1"
  [g5_ddqn]="${g5[*]} --set double_dqn=true"
  [g5_duel]="${g5[*]} --set dueling=true"
  [g5_ddqn_duel]="${g5[*]} --set double_dqn=true --set dueling=true"
  [g5_r200k]="${g5[*]} --set replay_capacity=200000"
  [g5_ddqn_r200k]="${g5[*]} --set double_dqn=true --set replay_capacity=200000"
  [g5_n3]="${g5[*]} --set n_step=3"
  [g5_n3_ddqn]="${g5[*]} --set n_step=3 --set double_dqn=true"
  [g5_n3_duel]="${g5[*]} --set n_step=3 --set dueling=true"
  [g5_n3_duel_ddqn]="${g5[*]} --set n_step=3 --set dueling=true --set double_dqn=true"
  [g5_n5]="${g5[*]} --set n_step=5"
  [g5_t2000_n3]="${g5[*]} --set target_update_interval=2000 --set n_step=3"
  [g5_t4000]="${g5[*]} --set target_update_interval=4000"
)
order=(base g5 g5_rs01 g5_ddqn g5_duel g5_ddqn_duel g5_r200k g5_ddqn_r200k g5_n3 g5_n3_ddqn g5_n3_duel
       g5_n3_duel_ddqn g5_n5 g5_t2000_n3 g5_t4000)
[ $# -gt 0 ] && order=("$@")
for name in "${order[@]}"; do
  [ -v "rows[$name]" ] || { echo "dqn_rows.sh: no row '$name'; rows: ${!rows[*]}" >&2; exit 2; }
  echo "== $name"
  # The row's overrides hold no spaces inside a value, so word splitting is what is wanted here.
  # shellcheck disable=SC2086
  bash "$here/sweep.sh" "$out/$name" dqn paper "1 2 3" "${base[@]}" ${rows[$name]}
done
