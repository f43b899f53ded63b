#!/usr/bin/env bash
# usage: bash scripts/slurm/start.sh STATE_DIR
#
# Starts a one-node Slurm cluster on localhost (munge, slurmctld, slurmd) whose
# configuration, state, spool, logs and PID files all live in STATE_DIR, and
# waits until the node is idle. Needs root and the Debian packages slurmctld,
# slurmd, slurm-client and munge. Clients find the cluster through
#   export SLURM_CONF=STATE_DIR/slurm.conf
# (also written to STATE_DIR/env.sh). Stop it with scripts/slurm/stop.sh STATE_DIR.
#
# No systemd, no cgroups, no database: processes are tracked by /proc, and
# per-task results go to STATE_DIR/jobcomp.txt (jobcomp/filetxt), one line per
# finished job or array task.
set -euo pipefail

state=${1:?usage: start.sh STATE_DIR}
ready_timeout=${AEROGRAD_SLURM_READY_TIMEOUT:-60}

if [ "$(id -u)" -ne 0 ]; then
  echo "start.sh: needs root (slurmd runs jobs as their owner and munged needs the munge user)" >&2
  exit 1
fi
for tool in munged munge unmunge slurmctld slurmd sinfo; do
  command -v "$tool" >/dev/null || { echo "start.sh: '$tool' not found (install slurmctld slurmd slurm-client munge)" >&2; exit 1; }
done

mkdir -p "$state"
state=$(cd "$state" && pwd)
mkdir -p "$state/ctld" "$state/spool" "$state/log" "$state/pids"

log() { echo "slurm: $*" >&2; }

# The PID files the daemons write are not enough: slurmctld removes its own as
# soon as shutdown begins, so keep a copy of every PID for stop.sh.
remember_pid() { echo "$2" >"$state/pids/$1"; }

# A PID names a live daemon only if it is not a zombie (PID 1 reaps slowly
# here) and still runs the program we started.
alive() {
  local pid=$1 comm=$2 st
  [ -r "/proc/$pid/stat" ] || return 1
  st=$(sed 's/.*) //' "/proc/$pid/stat" 2>/dev/null | cut -d' ' -f1) || return 1
  [ "$st" != Z ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$comm" ]
}

dump_logs() {
  for f in "$state"/log/*.log; do
    [ -f "$f" ] || continue
    echo "---- $f (last 30 lines)" >&2
    tail -n 30 "$f" >&2
  done
}

# ------------------------------------------------------------------ munge
munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }
if munge_ok; then
  log "munged already running; using it"
else
  install -d -o munge -g munge -m 0700 /etc/munge
  install -d -o munge -g munge -m 0711 /var/lib/munge
  install -d -o munge -g munge -m 0755 /run/munge
  install -d -o munge -g munge -m 0700 /var/log/munge
  if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --keyfile=/etc/munge/munge.key
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
  rm -f /run/munge/munged.pid
  runuser -u munge -- /usr/sbin/munged </dev/null >"$state/log/munged.out" 2>&1
  for _ in $(seq 50); do
    munge_ok && break
    sleep 0.1
  done
  munge_ok || { log "munged did not come up"; cat "$state/log/munged.out" >&2; exit 1; }
  # munged daemonizes; its PID file is the only handle on it.
  remember_pid munged "$(cat /run/munge/munged.pid)"
  log "munged started (pid $(cat "$state/pids/munged"))"
fi

# ------------------------------------------------------------------ ports
# Not Slurm's default ports: a slurmctld that starts as primary asks any
# controller already listening on its port to hand over and shut down, so two
# clusters started side by side (two test runs on one machine) on the default
# port would stop each other. A free pair from a random place in 20000-29998.
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ctld_port=""
start=$((20000 + 2 * (RANDOM % 5000)))
for i in $(seq 0 499); do
  p=$((20000 + (start - 20000 + 2 * i) % 10000))
  if port_free "$p" && port_free $((p + 1)); then
    ctld_port=$p
    break
  fi
done
[ -n "$ctld_port" ] || { log "no free pair of ports found in 20000-29999"; exit 1; }

# ------------------------------------------------------------------ slurm.conf
# The node must be declared with the hardware slurmd detects, or it is drained.
hardware=$(slurmd -C | head -n 1 | sed 's/^NodeName=[^ ]* *//')
cat >"$state/slurm.conf" <<EOF
ClusterName=aerograd
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$((ctld_port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$state/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerParameters=batch_sched_delay=0
ReturnToService=2
KillWait=5
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
NodeName=localhost NodeAddr=127.0.0.1 $hardware State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
echo "export SLURM_CONF=$state/slurm.conf" >"$state/env.sh"
export SLURM_CONF=$state/slurm.conf

# ------------------------------------------------------------------ daemons
# In the foreground (-D) so that $! is the daemon itself; detached from the
# caller's terminal, process group and pipes, so that nothing waits on them.
setsid slurmctld -D -f "$SLURM_CONF" </dev/null >"$state/log/slurmctld.out" 2>&1 &
remember_pid slurmctld $!
setsid slurmd -D -N localhost -f "$SLURM_CONF" </dev/null >"$state/log/slurmd.out" 2>&1 &
remember_pid slurmd $!
log "slurmctld pid $(cat "$state/pids/slurmctld"), slurmd pid $(cat "$state/pids/slurmd")"

deadline=$((SECONDS + ready_timeout))
node=""
while [ $SECONDS -lt $deadline ]; do
  for d in slurmctld slurmd; do
    if ! alive "$(cat "$state/pids/$d")" "$d"; then
      log "$d exited during start-up"
      dump_logs
      exit 1
    fi
  done
  node=$(sinfo -h -N -n localhost -o %T 2>/dev/null || true)
  [ "$node" = idle ] && break
  sleep 0.5
done
if [ "$node" != idle ]; then
  log "node not idle after ${ready_timeout} s (state: '${node:-no answer}')"
  dump_logs
  exit 1
fi
log "node localhost idle; export SLURM_CONF=$SLURM_CONF"
