#!/usr/bin/env bash
# A one-node Slurm cluster in a folder of its own, for the Slurm executor's
# tests and for trying the executor by hand (docs/slurm.md).
#
#   slurm_cluster.sh start  DIR   start munged, slurmctld, slurmd; wait until the
#                                 node is idle; print `export SLURM_CONF=...`
#   slurm_cluster.sh stop   DIR   cancel its jobs, stop its daemons (pid files)
#   slurm_cluster.sh env    DIR   print `export SLURM_CONF=DIR/slurm.conf`
#   slurm_cluster.sh status DIR   its daemons, sinfo and squeue (exit 3: not running)
#
# Everything lives under DIR: slurm.conf, its own munge key, munged's socket,
# pid, log and seed files, Slurm's state, spool, logs and pid files. The ports
# are free ones chosen at start, so this cluster disturbs neither a system
# munge or Slurm nor another cluster started by this script. Each start begins
# with an empty job table (slurmctld -c).
#
# The daemons run as root (SlurmUser=root). Not root and no passwordless
# sudo: exit 77, which ctest reports as skipped.
set -euo pipefail
umask 022  # munged refuses a socket folder that not everyone may enter

usage() {
  echo "usage: $0 start|stop|env|status DIR" >&2
  exit 2
}
[ $# -eq 2 ] || usage
cmd=$1
case "$cmd" in start | stop | env | status) ;; *) usage ;; esac
mkdir -p "$2" 2>/dev/null || true
DIR=$(cd "$2" 2>/dev/null && pwd) || { echo "slurm_cluster: cannot use folder $2" >&2; exit 1; }
CONF=$DIR/slurm.conf
export SLURM_CONF=$CONF

# The daemons need root; the client commands (env, status) do not.
if [ "$cmd" = start ] || [ "$cmd" = stop ]; then
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
      exec sudo -n SLURM_CONF="$CONF" bash "$0" "$cmd" "$DIR"
    fi
    echo "slurm_cluster: $cmd needs root (slurmd runs jobs as their users), and" \
         "'sudo -n' is not available to $(id -un): skipping" >&2
    exit 77
  fi
fi

MUNGE_DIR=$DIR/munge
SOCKET=$MUNGE_DIR/munge.socket
# name, pid file, the process name /proc/PID/comm shows (a pid file can outlive
# its process, and the pid can be reused).
declare -A PIDFILE=([munged]=$MUNGE_DIR/munged.pid [slurmctld]=$DIR/run/slurmctld.pid
                    [slurmd]=$DIR/run/slurmd.pid)
declare -A LOGFILE=([munged]=$MUNGE_DIR/munged.log [slurmctld]=$DIR/log/slurmctld.log
                    [slurmd]=$DIR/log/slurmd.log)

# The pid of a running daemon NAME of this cluster, or nothing.
daemon_pid() {
  local name=$1 pid
  pid=$(cat "${PIDFILE[$name]}" 2>/dev/null) || return 0
  [[ "$pid" =~ ^[0-9]+$ ]] || return 0
  [ "$(cat /proc/"$pid"/comm 2>/dev/null)" = "$name" ] && echo "$pid"
  return 0
}

fail() {  # fail DAEMON WHAT
  local name=$1
  echo "slurm_cluster: $name $2" >&2
  for f in "${LOGFILE[$name]}" "$DIR/log/$name.out"; do
    if [ -s "$f" ]; then
      echo "--- last lines of $f" >&2
      tail -n 25 "$f" >&2
    fi
  done
  stop quiet  # no half cluster left behind; the logs stay
  exit 1
}

# A TCP port nothing listens on, below the ephemeral range (where an outgoing
# connection could take it before the daemon binds it).
free_port() {
  local lo p
  read -r lo _ </proc/sys/net/ipv4/ip_local_port_range
  [ "$lo" -gt 12000 ] || lo=30000
  for _ in $(seq 200); do
    p=$((10000 + RANDOM % (lo - 10000)))
    case " ${USED_PORTS:-} " in *" $p "*) continue ;; esac
    if command -v ss >/dev/null; then
      [ -z "$(ss -Htan "sport = :$p" 2>/dev/null)" ] || continue
    elif (exec 3<>/dev/tcp/127.0.0.1/"$p") 2>/dev/null; then
      continue
    fi
    USED_PORTS="${USED_PORTS:-} $p"
    echo "$p"
    return 0
  done
  echo "slurm_cluster: no free TCP port found" >&2
  exit 1
}

node_state() { sinfo -h -N -o %T 2>/dev/null | head -n 1; }

write_conf() {
  local host cpus mem ctld_port d_port
  host=$(hostname -s)
  cpus=$(nproc)
  # slurmd drains a node whose configured memory exceeds what it finds, so
  # take slurmd's own figure.
  mem=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
  [ -n "$mem" ] || mem=$(($(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024))
  USED_PORTS=""
  ctld_port=$(free_port)
  USED_PORTS=" $ctld_port"
  d_port=$(free_port)
  cat >"$CONF" <<EOF
# Written by scripts/slurm_cluster.sh: a one-node cluster in $DIR.
ClusterName=amflow
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$SOCKET
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
# Finished jobs stay in slurmctld's table (scontrol show job, squeue -t all)
# for an hour, so an executor can collect their state and exit code.
MinJobAge=3600
# Seconds between SIGTERM and SIGKILL when a job is cancelled or runs out of
# time (default 30).
KillWait=5
InactiveLimit=0
# Slurm 22.05 starts queued batch jobs from 1-second loops: the main one only
# every batch_sched_delay seconds (default 3), backfill every bf_interval
# (default 30). These make a trivial job take ~0.6 s instead of ~3 s, and an
# array of 20 on 2 CPUs ~5 s instead of ~24 s (benchmarks/slurm_overhead.sh).
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,bf_interval=1
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=${PIDFILE[slurmctld]}
SlurmdPidFile=${PIDFILE[slurmd]}
SlurmctldLogFile=${LOGFILE[slurmctld]}
SlurmdLogFile=${LOGFILE[slurmd]}
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munged() {
  mkdir -p "$MUNGE_DIR"
  chmod 755 "$MUNGE_DIR"
  if [ ! -s "$MUNGE_DIR/munge.key" ]; then
    dd if=/dev/urandom of="$MUNGE_DIR/munge.key" bs=1024 count=1 status=none
  fi
  chmod 400 "$MUNGE_DIR/munge.key"
  munged --socket="$SOCKET" --key-file="$MUNGE_DIR/munge.key" \
    --pid-file="${PIDFILE[munged]}" --log-file="${LOGFILE[munged]}" \
    --seed-file="$MUNGE_DIR/munged.seed" </dev/null >"$DIR/log/munged.out" 2>&1 ||
    fail munged "did not start"
  munge -n -S "$SOCKET" 2>/dev/null | unmunge -S "$SOCKET" >/dev/null 2>&1 ||
    fail munged "started but a credential does not round-trip through $SOCKET"
}

start() {
  if [ -n "$(daemon_pid munged)" ] && [ -n "$(daemon_pid slurmctld)" ] &&
     [ -n "$(daemon_pid slurmd)" ] && [ -n "$(node_state)" ]; then
    echo "slurm_cluster: already running in $DIR (node $(node_state))" >&2
    echo "export SLURM_CONF=$CONF"
    return 0
  fi
  # Half a cluster (a daemon died): start again from nothing.
  stop quiet
  for c in munged slurmctld slurmd; do
    command -v "$c" >/dev/null || { echo "slurm_cluster: $c not found: run scripts/install_deps.sh" >&2; exit 1; }
  done
  mkdir -p "$DIR"/{state,spool,log,run}
  rm -f "$DIR"/log/*.log "$DIR"/log/*.out
  write_conf
  start_munged
  # Both fork into the background once their ports are bound; they write
  # to their log files, and their own stdout goes to log/NAME.out.
  slurmctld -c -f "$CONF" </dev/null >"$DIR/log/slurmctld.out" 2>&1 ||
    fail slurmctld "did not start"
  slurmd -f "$CONF" -N "$(hostname -s)" </dev/null >"$DIR/log/slurmd.out" 2>&1 ||
    fail slurmd "did not start"
  local deadline=$((SECONDS + ${SLURM_CLUSTER_START_TIMEOUT:-30})) state=""
  while [ $SECONDS -lt $deadline ]; do
    for d in munged slurmctld slurmd; do
      [ -n "$(daemon_pid $d)" ] || { sleep 0.5; [ -n "$(daemon_pid $d)" ] || fail $d "exited during start"; }
    done
    state=$(node_state)
    case "$state" in idle) break ;; esac
    sleep 0.5
  done
  if [ "$state" != idle ]; then
    echo "slurm_cluster: node not idle after ${SLURM_CLUSTER_START_TIMEOUT:-30} s" \
         "(sinfo says '${state:-no answer}')" >&2
    sinfo -N -l >&2 || true
    fail slurmctld "or slurmd did not bring the node up"
  fi
  echo "slurm_cluster: running in $DIR (node $(hostname -s), $(nproc) CPUs)" >&2
  echo "export SLURM_CONF=$CONF"
}

# slurmstepd processes of this cluster: the ones holding a socket under our
# spool folder (they outlive slurmd, and their job's processes with them).
stepd_pids() {
  local inodes
  inodes=$(awk -v s="$DIR/spool/" 'index($NF, s) == 1 {print $7}' /proc/net/unix 2>/dev/null |
           sort -u | tr '\n' ' ')
  [ -n "$inodes" ] || return 0
  for fd in /proc/[0-9]*/fd/*; do
    local l
    l=$(readlink "$fd" 2>/dev/null) || continue
    case "$l" in socket:\[*\]) ;; *) continue ;; esac
    l=${l#socket:[}; l=${l%]}
    case " $inodes " in *" $l "*) fd=${fd#/proc/}; echo "${fd%%/*}" ;; esac
  done | sort -u
}

terminate() {  # terminate NAME PID...: TERM, wait up to 10 s, then KILL
  local name=$1
  shift
  [ $# -gt 0 ] || return 0
  kill -TERM "$@" 2>/dev/null || true
  for _ in $(seq 100); do
    local alive=0
    for p in "$@"; do  # a zombie is gone: init here reaps it seconds later
      local st
      st=$(awk '/^State:/ {print $2}' /proc/"$p"/status 2>/dev/null) || st=""
      [ -n "$st" ] && [ "$st" != Z ] && alive=1
    done
    [ $alive -eq 1 ] || return 0
    sleep 0.1
  done
  echo "slurm_cluster: $name ($*) ignored SIGTERM for 10 s: SIGKILL" >&2
  kill -KILL "$@" 2>/dev/null || true
}

stop() {
  local quiet=${1:-}
  if [ -n "$(daemon_pid slurmctld)" ] && [ -n "$(daemon_pid slurmd)" ]; then
    # Cancel jobs first: slurmd leaves running jobs (their slurmstepd) alone
    # when it stops. KillWait=5 bounds how long a job takes to go.
    local jobs
    jobs=$(squeue -h -o %A 2>/dev/null | tr '\n' ' ') || true
    if [ -n "${jobs// /}" ]; then
      # shellcheck disable=SC2086
      scancel $jobs 2>/dev/null || true
      for _ in $(seq 30); do
        [ -z "$(squeue -h -t R,CG,S -o %A 2>/dev/null)" ] && break
        sleep 0.5
      done
    fi
  fi
  for d in slurmd slurmctld munged; do
    local pid
    pid=$(daemon_pid $d)
    [ -n "$pid" ] && terminate "$d" "$pid"
  done
  # shellcheck disable=SC2046
  terminate slurmstepd $(stepd_pids)
  [ -n "$quiet" ] || echo "slurm_cluster: stopped (or was not running) in $DIR" >&2
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  env)
    [ -f "$CONF" ] || { echo "slurm_cluster: no $CONF: run '$0 start $DIR' first" >&2; exit 1; }
    echo "export SLURM_CONF=$CONF"
    ;;
  status)
    [ -f "$CONF" ] || { echo "slurm_cluster: no $CONF: not started" >&2; exit 1; }
    for d in munged slurmctld slurmd; do
      printf '%-10s %s\n' "$d" "$(p=$(daemon_pid $d); [ -n "$p" ] && echo "pid $p" || echo stopped)"
    done
    [ -n "$(daemon_pid slurmctld)" ] || { echo "slurm_cluster: not running in $DIR" >&2; exit 3; }
    sinfo && squeue --states=all
    ;;
esac
