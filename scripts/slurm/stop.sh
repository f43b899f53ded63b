#!/usr/bin/env bash
# usage: bash scripts/slurm/stop.sh STATE_DIR
#
# Stops what scripts/slurm/start.sh STATE_DIR started: cancels every job (job
# steps outlive slurmd), then stops slurmd, slurmctld and, if start.sh started
# it, munged, and waits until each has exited. Safe to call twice, or after a
# start that failed half-way.
set -uo pipefail

state=${1:?usage: stop.sh STATE_DIR}
[ -d "$state/pids" ] || exit 0
export SLURM_CONF=$state/slurm.conf

log() { echo "slurm: $*" >&2; }

alive() {
  local pid=$1 comm=$2 st
  [ -r "/proc/$pid/stat" ] || return 1
  st=$(sed 's/.*) //' "/proc/$pid/stat" 2>/dev/null | cut -d' ' -f1) || return 1
  [ "$st" != Z ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$comm" ]
}

pid_of() { [ -s "$state/pids/$1" ] && cat "$state/pids/$1"; }

# TERM, then KILL after `grace` seconds; returns once the process is gone.
stop_daemon() {
  local name=$1 grace=$2 pid
  pid=$(pid_of "$name") || return 0
  if alive "$pid" "$name"; then
    kill -TERM "$pid" 2>/dev/null
    local waited=0
    while alive "$pid" "$name" && [ $waited -lt $((grace * 10)) ]; do
      sleep 0.1
      waited=$((waited + 1))
    done
    if alive "$pid" "$name"; then
      log "$name (pid $pid) still running after ${grace} s; killing it"
      kill -KILL "$pid" 2>/dev/null
      while alive "$pid" "$name"; do sleep 0.1; done
    fi
    log "$name (pid $pid) stopped"
  fi
  rm -f "$state/pids/$name"
}

ctld=$(pid_of slurmctld) || ctld=""
if [ -n "$ctld" ] && alive "$ctld" slurmctld; then
  jobs=$(squeue -h -o %A 2>/dev/null | sort -u)
  if [ -n "$jobs" ]; then
    log "cancelling jobs: $(echo $jobs)"
    # shellcheck disable=SC2086
    scancel $jobs 2>/dev/null
    # KillWait=5: job steps get TERM, then KILL five seconds later.
    for _ in $(seq 150); do
      [ -z "$(squeue -h -o %A 2>/dev/null)" ] && break
      sleep 0.1
    done
  fi
fi

stop_daemon slurmd 20
stop_daemon slurmctld 20
stop_daemon munged 10
exit 0
