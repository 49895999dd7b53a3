# shellcheck shell=bash
# Helpers for the tests that talk to the one-node cluster
# (scripts/slurm_cluster.sh): sourced, not run. Every query here works without
# slurmdbd: finished jobs stay in slurmctld's table for MinJobAge (3600 s).

: "${SLURM_CONF:?SLURM_CONF must name the slurm.conf of the cluster}"
# A test run from inside a Slurm job must not inherit that job's allocation.
while read -r v; do
  [ "$v" = SLURM_CONF ] || unset "$v"
done < <(compgen -e | grep '^SLURM_' || true)

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# No cluster: the fixture's start was skipped (not root, no sudo): skip too.
require_cluster() {
  if ! scontrol ping >/dev/null 2>&1; then
    if [ "$(id -u)" -ne 0 ] && ! sudo -n true 2>/dev/null; then
      echo "no cluster at $SLURM_CONF (its start needs root): skipping" >&2
      exit 77
    fi
    fail "the cluster at $SLURM_CONF does not answer 'scontrol ping'"
  fi
}

# sbatch --parsable prints JOBID or JOBID;CLUSTER.
submit() {
  local out
  out=$(sbatch --parsable "$@") || fail "sbatch $* failed"
  echo "${out%%;*}"
}

# One line per array task, also for tasks still pending in the array's
# record (-r), and for finished ones (-t all):
#   TASK|STATE|RAW_EXIT|REASON, e.g. 2|FAILED|768|NonZeroExitCode
# RAW_EXIT is the wait status: exit code * 256 + signal.
tasks() {
  squeue -r -t all -h -j "$1" -O 'ArrayTaskID:|,State:|,exit_code:|,Reason:'
}

# Waits until every task of job $1 is in a final state, at most $2 seconds.
wait_final() {
  local job=$1 limit=$2 out deadline=$((SECONDS + $2))
  while [ $SECONDS -lt $deadline ]; do
    if out=$(tasks "$job" 2>/dev/null) && [ -n "$out" ] &&
       ! cut -d'|' -f2 <<<"$out" | grep -qvE \
         '^(COMPLETED|FAILED|CANCELLED|TIMEOUT|OUT_OF_MEMORY|NODE_FAIL|PREEMPTED|BOOT_FAIL|DEADLINE)$'; then
      return 0
    fi
    sleep 0.2
  done
  echo "job $job after $limit s:" >&2
  tasks "$job" >&2 || true
  fail "job $job did not finish within $limit s"
}

# A field of `scontrol -o show job JOB_TASK` (one line per job record):
# field 3_2 ExitCode -> 3:0 (exit code:signal).
field() {
  scontrol -o show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1
}
